"""Scenarios: world geometry, robot, dynamics, food and sensors, loaded from TOML and validated.

A scenario lists rooms (axis-aligned rectangles) and doors (openings in a wall two rooms share); walls
are derived from them, never listed. Every object validates itself at construction, and
:func:`load_scenario` attributes any error to its file and field, so nothing starts from a bad file.

>>> s = load_scenario("two_rooms")
>>> [r.name for r in s.rooms], s.doors[0].center, len(s.walls)
(['A', 'B'], (10.0, 5.0), 6)
>>> n_room_scenario(4, layout="grid").n_doors
4
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields
from enum import StrEnum
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from acquire_pymunk._toml import toml_document
from acquire_pymunk.dynamics import TWO_PI, DynamicsParams
from acquire_pymunk.errors import ConfigError, ScenarioError
from acquire_pymunk.geometry import (
    LINE_TOLERANCE,
    Interval,
    Orientation,
    Segment,
    WallSet,
    point_segment_distance,
    wall_lines,
)

__all__ = [
    "MAX_COORDINATE",
    "MAX_LENGTH",
    "MAX_ROOMS",
    "MAX_SONARS",
    "Door",
    "DoorOpening",
    "FoodSpec",
    "RespawnRule",
    "RobotSpec",
    "Room",
    "Scenario",
    "SensorSpec",
    "bundled_scenario_dir",
    "bundled_scenarios",
    "load_scenario",
    "n_room_scenario",
    "scenario_from_dict",
    "scenario_to_toml",
]

Point = tuple[float, float]
Layout = Literal["row", "grid"]


class RespawnRule(StrEnum):
    """Where food reappears once eaten."""

    ROOM_CENTRE = "room_centre"
    """At the centre of a room the robot is not in, drawn uniformly among those rooms (the paper)."""
    RANDOM_POINT = "random_point"
    """At a uniform point of a room the robot is not in, at least one robot diameter from its walls."""


MAX_COORDINATE = 10_000.0
"""Feet: every coordinate of a world lies in [-MAX_COORDINATE, MAX_COORDINATE] (so sizes,
squared distances and the 1 ft analysis grid stay finite and small)."""

MAX_LENGTH = 2 * MAX_COORDINATE
"""Feet: the largest range or radius (sonar range, food range, eat radius, robot radius)."""

MAX_ROOMS = 256
"""Rooms in one world (wall derivation compares every pair)."""

MAX_SONARS = 64
"""Sonars on the robot (each is a ray cast per step and a learning feature)."""


def _number(
    name: str, value: object, *, positive: bool = False, limit: float | None = None
) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(name, value, "must be a number")
    try:
        value = float(value)
    except OverflowError:  # an integer beyond a float
        raise ConfigError(name, value, "must be finite") from None
    if not math.isfinite(value):
        raise ConfigError(name, value, "must be finite")
    if positive and value <= 0.0:
        raise ConfigError(name, value, "must be positive")
    if limit is not None and abs(value) > limit:
        raise ConfigError(name, value, f"must lie within ±{limit:g} (the package's limit)")
    return value


def _point(name: str, value: object) -> Point:
    if not isinstance(value, tuple | list) or len(value) != 2:
        raise ConfigError(name, value, "must be a pair of numbers [x, y]")
    return (
        _number(name, value[0], limit=MAX_COORDINATE),
        _number(name, value[1], limit=MAX_COORDINATE),
    )


@dataclass(frozen=True)
class Room:
    """An axis-aligned rectangular room; ``min``/``max`` are opposite corners, in feet."""

    name: str
    min: Point
    max: Point

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError("name", self.name, "must be a non-empty string")
        object.__setattr__(self, "min", _point("min", self.min))
        object.__setattr__(self, "max", _point("max", self.max))
        if self.width <= 0.0 or self.height <= 0.0:
            raise ConfigError(
                "max", self.max, f"must exceed min {self.min} in both x and y (sizes are positive)"
            )

    @property
    def width(self) -> float:
        """Extent in x, feet."""
        return self.max[0] - self.min[0]

    @property
    def height(self) -> float:
        """Extent in y, feet."""
        return self.max[1] - self.min[1]

    @property
    def centre(self) -> Point:
        """Centre of the rectangle."""
        return ((self.min[0] + self.max[0]) / 2.0, (self.min[1] + self.max[1]) / 2.0)

    def contains(self, x: float, y: float) -> bool:
        """Whether the closed rectangle holds the point."""
        return self.min[0] <= x <= self.max[0] and self.min[1] <= y <= self.max[1]

    def edges(self) -> list[tuple[Orientation, float, Interval]]:
        """The four edges as ``(orientation, coordinate, span)``."""
        (x0, y0), (x1, y1) = self.min, self.max
        return [
            ("horizontal", y0, (x0, x1)),
            ("horizontal", y1, (x0, x1)),
            ("vertical", x0, (y0, y1)),
            ("vertical", x1, (y0, y1)),
        ]


@dataclass(frozen=True)
class Door:
    """An opening of ``width`` feet centred at ``center`` in the wall rooms ``rooms`` share."""

    rooms: tuple[str, str]
    center: Point
    width: float

    def __post_init__(self) -> None:
        rooms = self.rooms
        if (
            not isinstance(rooms, tuple | list)
            or len(rooms) != 2
            or not all(isinstance(r, str) for r in rooms)
        ):
            raise ConfigError("rooms", rooms, "must be a pair of room names")
        if rooms[0] == rooms[1]:
            raise ConfigError("rooms", rooms, "a door joins two different rooms")
        object.__setattr__(self, "rooms", (rooms[0], rooms[1]))
        object.__setattr__(self, "center", _point("center", self.center))
        object.__setattr__(self, "width", _number("width", self.width, positive=True))


@dataclass(frozen=True)
class DoorOpening:
    """Where a door lies, derived from its rooms: the wall line and the open span on it."""

    orientation: Orientation
    coordinate: float
    span: Interval
    rooms: tuple[int, int]
    center: Point


@dataclass(frozen=True)
class RobotSpec:
    """The robot's body and start pose."""

    radius: float = 0.5
    """Disk radius, feet."""
    start: Point = (5.0, 1.0)
    """Start position of the centre, feet."""
    heading: float = math.pi / 2
    """Start heading, radians in [0, 2π)."""

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "radius", _number("radius", self.radius, positive=True, limit=MAX_LENGTH)
        )
        object.__setattr__(self, "start", _point("start", self.start))
        heading = _number("heading", self.heading)
        if not 0.0 <= heading < TWO_PI:
            raise ConfigError("heading", heading, "must lie in [0, 2π) radians")
        object.__setattr__(self, "heading", heading)


@dataclass(frozen=True)
class FoodSpec:
    """The food object."""

    start: Point = (5.0, 5.0)
    """Position of the first piece, feet."""
    eat_radius: float = 2.0
    """The food is eaten when the robot's centre is within this distance, feet."""
    respawn: RespawnRule = RespawnRule.ROOM_CENTRE
    """Where food reappears once eaten."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _point("start", self.start))
        object.__setattr__(
            self,
            "eat_radius",
            _number("eat_radius", self.eat_radius, positive=True, limit=MAX_LENGTH),
        )
        try:
            object.__setattr__(self, "respawn", RespawnRule(self.respawn))
        except ValueError:
            allowed = ", ".join(repr(r.value) for r in RespawnRule)
            raise ConfigError("respawn", self.respawn, f"must be one of {allowed}") from None


@dataclass(frozen=True)
class SensorSpec:
    """The robot's sensors."""

    sonar_bearings_deg: tuple[float, ...] = (0.0, 30.0, -30.0, -135.0, 135.0)
    """Sonar bearings relative to the heading, degrees in (−180, 180], positive to the left."""
    sonar_range: float = 30.0
    """Sonar readings are capped at this distance, feet."""
    food_range: float = 10.0
    """The food is visible within this distance of the robot's centre, feet."""

    def __post_init__(self) -> None:
        b = self.sonar_bearings_deg
        if not isinstance(b, tuple | list) or not b:
            raise ConfigError("sonar_bearings_deg", b, "must be a non-empty list of degrees")
        if len(b) > MAX_SONARS:
            raise ConfigError(
                "sonar_bearings_deg", f"{len(b)} bearings", f"at most {MAX_SONARS} sonars"
            )
        bearings = tuple(_number(f"sonar_bearings_deg[{i}]", v) for i, v in enumerate(b))
        for i, v in enumerate(bearings):
            if not -180.0 < v <= 180.0:
                raise ConfigError(f"sonar_bearings_deg[{i}]", v, "must lie in (-180, 180] degrees")
        if len(set(bearings)) != len(bearings):
            raise ConfigError("sonar_bearings_deg", bearings, "has duplicate bearings")
        object.__setattr__(self, "sonar_bearings_deg", bearings)
        object.__setattr__(
            self,
            "sonar_range",
            _number("sonar_range", self.sonar_range, positive=True, limit=MAX_LENGTH),
        )
        object.__setattr__(
            self,
            "food_range",
            _number("food_range", self.food_range, positive=True, limit=MAX_LENGTH),
        )

    @property
    def sonar_bearings(self) -> tuple[float, ...]:
        """Sonar bearings in radians."""
        return tuple(math.radians(b) for b in self.sonar_bearings_deg)

    @property
    def sonar_names(self) -> tuple[str, ...]:
        """Observation names of the sonars: ``sonar_0``, ``sonar_30``, ``sonar_-30``, …"""
        return tuple(f"sonar_{b:g}" for b in self.sonar_bearings_deg)


@dataclass(frozen=True)
class Scenario:
    """A whole world: rooms, doors, robot, dynamics, food and sensors.

    Derived geometry (walls, door openings, bounds) is computed from the rooms and doors on demand.
    Construction validates the whole world and raises :class:`ScenarioError` naming the field.
    """

    name: str
    rooms: tuple[Room, ...]
    doors: tuple[Door, ...]
    robot: RobotSpec = field(default_factory=RobotSpec)
    dynamics: DynamicsParams = field(default_factory=DynamicsParams)
    food: FoodSpec = field(default_factory=FoodSpec)
    sensors: SensorSpec = field(default_factory=SensorSpec)
    description: str = ""
    source: str | None = field(default=None, compare=False)
    """The file the scenario was read from, if any (for messages only)."""

    def __post_init__(self) -> None:
        try:
            self._validate()
        except ConfigError as err:
            raise _as_scenario_error(err, self.source or f"scenario {self.name!r}") from None

    # ---- derived geometry -------------------------------------------------------------------
    @property
    def n_rooms(self) -> int:
        """Number of rooms."""
        return len(self.rooms)

    @property
    def n_doors(self) -> int:
        """Number of doors."""
        return len(self.doors)

    @cached_property
    def room_index(self) -> dict[str, int]:
        """Room name to index (file order)."""
        return {r.name: i for i, r in enumerate(self.rooms)}

    @cached_property
    def door_openings(self) -> tuple[DoorOpening, ...]:
        """Each door's wall line and open span."""
        return tuple(self._opening(i) for i in range(len(self.doors)))

    @cached_property
    def room_doors(self) -> tuple[tuple[int, ...], ...]:
        """For each room, the indices of the doors in its walls."""
        return tuple(
            tuple(d for d, o in enumerate(self.door_openings) if r in o.rooms)
            for r in range(len(self.rooms))
        )

    @cached_property
    def walls(self) -> tuple[Segment, ...]:
        """The wall segments: room boundaries merged where shared, door openings cut out."""
        edges = [e for room in self.rooms for e in room.edges()]
        openings = [(o.orientation, o.coordinate, o.span) for o in self.door_openings]
        return wall_lines(edges, openings)

    @cached_property
    def wall_set(self) -> WallSet:
        """The walls as arrays for vectorised queries."""
        return WallSet(self.walls)

    @cached_property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, y_min, x_max, y_max)`` over all rooms."""
        return (
            min(r.min[0] for r in self.rooms),
            min(r.min[1] for r in self.rooms),
            max(r.max[0] for r in self.rooms),
            max(r.max[1] for r in self.rooms),
        )

    def room_at(self, x: float, y: float, previous: int | None = None) -> int | None:
        """Index of the room holding ``(x, y)``; on a shared boundary, ``previous`` if it holds it.

        Returns ``None`` for a point outside every room.
        """
        if previous is not None and self.rooms[previous].contains(x, y):
            return previous
        for i, room in enumerate(self.rooms):
            if room.contains(x, y):
                return i
        return None

    def inside(self, x: float, y: float) -> bool:
        """Whether a point lies in the world (in some room, doorways included)."""
        return self.room_at(x, y) is not None

    def clearance(self, x: float, y: float) -> float:
        """Distance from a point to the nearest wall, feet."""
        return min(point_segment_distance(x, y, w) for w in self.walls)

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (validated again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return Scenario(**values)

    def save(self, path: str | Path) -> Path:
        """Write the scenario as a TOML file that :func:`load_scenario` reads back."""
        path = Path(path)
        path.write_text(scenario_to_toml(self), encoding="utf-8")
        return path

    def summary(self) -> str:
        """A short human-readable description."""
        x0, y0, x1, y1 = self.bounds
        lines = [
            f"scenario {self.name}" + (f" ({self.source})" if self.source else ""),
            *([f"  {self.description}"] if self.description else []),
            f"  world      [{x0:g}, {x1:g}] x [{y0:g}, {y1:g}] ft, "
            f"{self.n_rooms} rooms, {self.n_doors} doors, {len(self.walls)} wall segments",
        ]
        for i, r in enumerate(self.rooms):
            lines.append(
                f"  room {i} {r.name:<4} [{r.min[0]:g}, {r.max[0]:g}] x [{r.min[1]:g}, {r.max[1]:g}]"
                f"  doors {list(self.room_doors[i])}"
            )
        for i, d in enumerate(self.doors):
            lines.append(
                f"  door {i} {d.rooms[0]}-{d.rooms[1]} centre ({d.center[0]:g}, {d.center[1]:g}) "
                f"width {d.width:g}"
            )
        rb, dy, fd, sn = self.robot, self.dynamics, self.food, self.sensors
        lines += [
            f"  robot      radius {rb.radius:g}, start ({rb.start[0]:g}, {rb.start[1]:g}), "
            f"heading {math.degrees(rb.heading):g} deg",
            f"  dynamics   friction {dy.friction:g}, max speed {dy.max_speed:g}, "
            f"max turn {dy.max_angular_speed:.6g} rad/step, {dy.n_actions} actions",
            f"  food       first ({fd.start[0]:g}, {fd.start[1]:g}), eat within {fd.eat_radius:g}, "
            f"respawn {fd.respawn.value}",
            f"  sensors    sonars {list(sn.sonar_bearings_deg)} deg, range {sn.sonar_range:g}; "
            f"food range {sn.food_range:g}",
        ]
        return "\n".join(lines)

    # ---- validation -------------------------------------------------------------------------
    def _validate(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError("name", self.name, "must be a non-empty string")
        for fname, kind in (
            ("robot", RobotSpec),
            ("dynamics", DynamicsParams),
            ("food", FoodSpec),
            ("sensors", SensorSpec),
        ):
            if not isinstance(getattr(self, fname), kind):
                raise ConfigError(fname, getattr(self, fname), f"must be a {kind.__name__}")
        object.__setattr__(self, "rooms", tuple(self.rooms))
        object.__setattr__(self, "doors", tuple(self.doors))
        if len(self.rooms) < 2:
            raise ConfigError(
                "rooms", len(self.rooms), "a world needs at least two rooms (food changes rooms)"
            )
        if len(self.rooms) > MAX_ROOMS:
            raise ConfigError("rooms", len(self.rooms), f"at most {MAX_ROOMS} rooms")
        diameter = 2.0 * self.robot.radius
        # random_point food keeps a robot diameter from the walls, so such rooms need two more
        need = 2.0 * diameter if self.food.respawn is RespawnRule.RANDOM_POINT else diameter
        for i, room in enumerate(self.rooms):
            if min(room.width, room.height) <= need:
                why = (
                    "random_point food needs more than two robot diameters"
                    if self.food.respawn is RespawnRule.RANDOM_POINT
                    else "the robot needs more than its diameter"
                )
                raise ConfigError(
                    f"rooms[{i}]",
                    room.name,
                    f"is {room.width:g} x {room.height:g} ft; {why} ({need:g} ft) in both x and y",
                )
        seen: dict[str, int] = {}
        for i, room in enumerate(self.rooms):
            if room.name in seen:
                raise ConfigError(f"rooms[{i}].name", room.name, "room names must be unique")
            seen[room.name] = i
        for i in range(len(self.rooms)):
            for j in range(i):
                if _overlap_area(self.rooms[i], self.rooms[j]) > 0.0:
                    raise ConfigError(
                        f"rooms[{i}]",
                        self.rooms[i].name,
                        f"overlaps room {self.rooms[j].name!r} (rooms may share walls, not area)",
                    )
        for i, door in enumerate(self.doors):
            for name in door.rooms:
                if name not in seen:
                    raise ConfigError(
                        f"doors[{i}].rooms", list(door.rooms), f"unknown room {name!r}"
                    )
        openings = self.door_openings  # validates each door's place on its wall
        for i, (door, op) in enumerate(zip(self.doors, openings, strict=True)):
            if door.width <= diameter:
                raise ConfigError(
                    f"doors[{i}].width",
                    door.width,
                    f"must exceed the robot's diameter {diameter:g} or the robot cannot pass",
                )
            for j in range(i):
                other = openings[j]
                if (
                    other.orientation == op.orientation
                    and abs(other.coordinate - op.coordinate) <= LINE_TOLERANCE
                    and other.span[0] < op.span[1]
                    and op.span[0] < other.span[1]
                ):
                    raise ConfigError(
                        f"doors[{i}].center", door.center, f"overlaps the opening of doors[{j}]"
                    )
        self._check_connected()
        if self.dynamics.max_speed >= diameter:
            raise ConfigError(
                "dynamics.max_speed",
                self.dynamics.max_speed,
                f"must be below the robot's diameter {diameter:g}, "
                "or the robot could pass through a wall in one step",
            )
        sx, sy = self.robot.start
        if not self.inside(sx, sy):
            raise ConfigError("robot.start", list(self.robot.start), "lies outside every room")
        gap = self.clearance(sx, sy)
        if gap < self.robot.radius:
            raise ConfigError(
                "robot.start",
                list(self.robot.start),
                f"the robot (radius {self.robot.radius:g}) overlaps a wall {gap:.3g} ft away",
            )
        fx, fy = self.food.start
        if not self.inside(fx, fy):
            raise ConfigError("food.start", list(self.food.start), "lies outside the world")

    def _opening(self, i: int) -> DoorOpening:
        door = self.doors[i]
        a, b = (self.room_index[n] for n in door.rooms)
        shared = _shared_wall(self.rooms[a], self.rooms[b])
        where = f"doors[{i}]"
        if shared is None:
            raise ConfigError(
                f"{where}.rooms", list(door.rooms), "these rooms share no wall to put a door in"
            )
        orient, coord, (lo, hi) = shared
        cx, cy = door.center
        along, across = (cx, cy) if orient == "horizontal" else (cy, cx)
        if abs(across - coord) > LINE_TOLERANCE or not lo <= along <= hi:
            line = f"y = {coord:g}" if orient == "horizontal" else f"x = {coord:g}"
            axis = "x" if orient == "horizontal" else "y"
            raise ConfigError(
                f"{where}.center",
                list(door.center),
                f"is not on the wall rooms {door.rooms[0]!r} and {door.rooms[1]!r} share "
                f"({line}, {axis} in [{lo:g}, {hi:g}])",
            )
        span = (along - door.width / 2.0, along + door.width / 2.0)
        if span[0] < lo - LINE_TOLERANCE or span[1] > hi + LINE_TOLERANCE:
            raise ConfigError(
                f"{where}.width",
                door.width,
                f"the opening [{span[0]:g}, {span[1]:g}] does not fit in the shared wall "
                f"[{lo:g}, {hi:g}] (a door may not be wider than its wall)",
            )
        return DoorOpening(orient, coord, span, (a, b), door.center)

    def _check_connected(self) -> None:
        parent = list(range(len(self.rooms)))

        def find(i: int) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for op in self.door_openings:
            parent[find(op.rooms[0])] = find(op.rooms[1])
        root = find(0)
        cut = [r.name for i, r in enumerate(self.rooms) if find(i) != root]
        if cut:
            raise ConfigError(
                "doors",
                len(self.doors),
                f"the rooms are not all connected by doors: {cut} cannot be reached from "
                f"{self.rooms[0].name!r}",
            )


def _overlap_area(a: Room, b: Room) -> float:
    w = min(a.max[0], b.max[0]) - max(a.min[0], b.min[0])
    h = min(a.max[1], b.max[1]) - max(a.min[1], b.min[1])
    if w <= LINE_TOLERANCE or h <= LINE_TOLERANCE:
        return 0.0
    return w * h


def _shared_wall(a: Room, b: Room) -> tuple[Orientation, float, Interval] | None:
    """The stretch of wall two rooms have in common, if it has positive length."""
    for ea in a.edges():
        for eb in b.edges():
            if ea[0] != eb[0] or abs(ea[1] - eb[1]) > LINE_TOLERANCE:
                continue
            lo, hi = max(ea[2][0], eb[2][0]), min(ea[2][1], eb[2][1])
            if hi - lo > LINE_TOLERANCE:
                return (ea[0], ea[1], (lo, hi))
    return None


def _as_scenario_error(err: ConfigError, source: str) -> ScenarioError:
    return ScenarioError(err.field, err.value, err.problem, err.source or source)


# ---- TOML -----------------------------------------------------------------------------------

_TOP_KEYS = {"name", "description", "rooms", "doors", "robot", "dynamics", "food", "sensors"}
_TABLE_KEYS: dict[str, set[str]] = {
    "rooms": {"name", "min", "max"},
    "doors": {"rooms", "center", "width"},
    "robot": {f.name for f in fields(RobotSpec)},
    "dynamics": {f.name for f in fields(DynamicsParams)},
    "food": {f.name for f in fields(FoodSpec)},
    "sensors": {f.name for f in fields(SensorSpec)},
}


def _check_keys(table: object, path: str, allowed: set[str]) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise ConfigError(path, table, "must be a table")
    for key in table:
        if key not in allowed:
            raise ConfigError(
                f"{path}.{key}" if path else key,
                table[key],
                f"unknown key; expected one of {sorted(allowed)}",
            )
    return table


def _build(kind: type, table: dict[str, Any], path: str) -> Any:
    kwargs = dict(table)
    for key in ("sonar_bearings_deg", "linear_accelerations", "angular_accelerations", "rooms"):
        if key in kwargs and isinstance(kwargs[key], list):
            kwargs[key] = tuple(kwargs[key])
    try:
        return kind(**kwargs)
    except ConfigError as err:
        raise err.within(path) from None


def scenario_from_dict(data: dict[str, Any], source: str | None = None) -> Scenario:
    """Build a scenario from the parsed contents of a TOML file.

    Args:
        data: the TOML document as a dict.
        source: the file it came from, for error messages.

    Raises:
        ScenarioError: naming the file, the field and the value at the first problem.
    """
    where = source or "<scenario>"
    try:
        _check_keys(data, "", _TOP_KEYS)
        name = data.get("name", Path(source).stem if source else "")
        if not isinstance(name, str) or not name:
            raise ConfigError("name", name, "must be a non-empty string")
        description = data.get("description", "")
        if not isinstance(description, str):
            raise ConfigError("description", description, "must be a string")
        rooms, doors = [], []
        for key, kind, out in (("rooms", Room, rooms), ("doors", Door, doors)):
            items = data.get(key, [] if key == "doors" else None)
            if not isinstance(items, list) or (key == "rooms" and not items):
                raise ConfigError(key, items, f"must be an array of tables ([[{key}]] entries)")
            for i, item in enumerate(items):
                path = f"{key}[{i}]"
                table = _check_keys(item, path, _TABLE_KEYS[key])
                missing = sorted(_TABLE_KEYS[key] - set(table))
                if missing:
                    raise ConfigError(path, table, f"missing required key(s) {missing}")
                out.append(_build(kind, table, path))
        parts: dict[str, Any] = {}
        for key, kind in (
            ("robot", RobotSpec),
            ("dynamics", DynamicsParams),
            ("food", FoodSpec),
            ("sensors", SensorSpec),
        ):
            table = _check_keys(data.get(key, {}), key, _TABLE_KEYS[key])
            parts[key] = _build(kind, table, key)
        return Scenario(
            name=name,
            rooms=tuple(rooms),
            doors=tuple(doors),
            description=description,
            source=where,
            **parts,
        )
    except ConfigError as err:
        raise _as_scenario_error(err, where) from None


def bundled_scenario_dir() -> Path:
    """The folder of bundled scenario files (inside the wheel, or ``scenarios/`` in a checkout)."""
    packaged = resources.files("acquire_pymunk") / "scenarios"
    if packaged.is_dir():
        return Path(str(packaged))
    return Path(__file__).resolve().parent.parent / "scenarios"


def bundled_scenarios() -> list[str]:
    """Names of the bundled scenarios, sorted."""
    return sorted(p.stem for p in bundled_scenario_dir().glob("*.toml"))


def load_scenario(name_or_path: str | Path | Scenario) -> Scenario:
    """Load a bundled scenario by name, or a TOML file by path.

    Args:
        name_or_path: ``"two_rooms"``, ``"path/to/world.toml"`` or an already built scenario.

    Raises:
        ScenarioError: for an unknown name, an unreadable file or any invalid field.
    """
    if isinstance(name_or_path, Scenario):
        return name_or_path
    text = str(name_or_path)
    path = Path(text)
    if not (path.suffix == ".toml" or path.exists() or "/" in text):
        path = bundled_scenario_dir() / f"{text}.toml"
        if not path.exists():
            raise ScenarioError(
                "", text, f"no bundled scenario {text!r}; bundled: {bundled_scenarios()}", text
            )
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise ScenarioError("", text, f"cannot read the file: {err.strerror}", str(path)) from None
    try:
        # a byte-order mark (as some Windows editors write) is not part of the TOML
        data = tomllib.loads(raw.decode("utf-8-sig"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise ScenarioError("", text, f"not valid TOML: {err}", str(path)) from None
    return scenario_from_dict(data, str(path))


def scenario_to_toml(s: Scenario) -> str:
    """Serialise a scenario to TOML (the inverse of :func:`load_scenario`)."""
    data: dict[str, Any] = {"name": s.name}
    if s.description:
        data["description"] = s.description
    data["rooms"] = [{"name": r.name, "min": r.min, "max": r.max} for r in s.rooms]
    data["doors"] = [{"rooms": d.rooms, "center": d.center, "width": d.width} for d in s.doors]
    for key in ("robot", "dynamics", "food", "sensors"):
        part = getattr(s, key)
        data[key] = {f.name: getattr(part, f.name) for f in fields(part)}
    return toml_document(data)


def _room_names(n: int) -> list[str]:
    letters = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
    return [letters[i] if n <= len(letters) else f"R{i}" for i in range(n)]


def n_room_scenario(
    n: int,
    layout: Layout = "row",
    *,
    room_size: float = 10.0,
    door_width: float = 3.0,
    name: str | None = None,
    **parts: Any,
) -> Scenario:
    """An ``n``-room world of square rooms in a row or a grid, with a centred door in every shared wall.

    The grid has ``ceil(sqrt(n))`` columns, filled row by row from the bottom left. The robot starts
    in room A as in the paper, 1 ft above its bottom wall and facing up; the first food is at A's
    centre.

    Args:
        n: number of rooms, at least 2.
        layout: ``"row"`` or ``"grid"``.
        room_size: side of each room, feet.
        door_width: width of each door, feet.
        name: scenario name (default ``rooms{n}_{layout}``).
        **parts: ``robot``, ``dynamics``, ``food`` or ``sensors`` to replace the paper's defaults.

    >>> s = n_room_scenario(3)
    >>> [d.center for d in s.doors]
    [(10.0, 5.0), (20.0, 5.0)]
    """
    if isinstance(n, bool) or not isinstance(n, int) or not 2 <= n <= MAX_ROOMS:
        raise ScenarioError(
            "n", n, f"an n-room world needs an integer 2 <= n <= {MAX_ROOMS}", "n_room_scenario"
        )
    if layout not in ("row", "grid"):
        raise ScenarioError("layout", layout, "must be 'row' or 'grid'", "n_room_scenario")
    cols = n if layout == "row" else math.ceil(math.sqrt(n))
    names = _room_names(n)
    size = _number("room_size", room_size, positive=True, limit=MAX_LENGTH)
    cells = {(i % cols, i // cols): i for i in range(n)}
    rooms = tuple(
        Room(names[i], (c * size, r * size), ((c + 1) * size, (r + 1) * size))
        for (c, r), i in cells.items()
    )
    doors = []
    for (c, r), i in cells.items():
        if (c + 1, r) in cells:
            doors.append(
                Door(
                    (names[i], names[cells[c + 1, r]]),
                    ((c + 1) * size, (r + 0.5) * size),
                    door_width,
                )
            )
        if (c, r + 1) in cells:
            doors.append(
                Door(
                    (names[i], names[cells[c, r + 1]]),
                    ((c + 0.5) * size, (r + 1) * size),
                    door_width,
                )
            )
    defaults: dict[str, Any] = {
        "robot": RobotSpec(start=(size / 2.0, 1.0)),
        "food": FoodSpec(start=(size / 2.0, size / 2.0)),
    }
    defaults.update(parts)
    return Scenario(
        name=name or f"rooms{n}_{layout}",
        rooms=rooms,
        doors=tuple(doors),
        description=f"{n} rooms of {size:g} ft in a {layout}, a {door_width:g} ft door in every "
        "shared wall",
        **defaults,
    )
