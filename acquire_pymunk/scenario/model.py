"""The scenario: a whole world of rooms, doors, obstacles, robot, dynamics, food and sensors.

Derived geometry (walls, door openings, bounds) is computed from the rooms, doors and obstacles
on demand.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from acquire_pymunk._rooms import room_at
from acquire_pymunk.dynamics import DynamicsParams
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
from acquire_pymunk.scenario.food import FoodSpec
from acquire_pymunk.scenario.parts import (
    DOOR_SIDES,
    Door,
    DoorOpening,
    Obstacle,
    RobotSpec,
    Room,
    SensorSpec,
)
from acquire_pymunk.scenario.summary import scenario_summary
from acquire_pymunk.scenario.validation import validate

__all__ = ["Scenario"]


@dataclass(frozen=True)
class Scenario:
    """A whole world: rooms, doors, obstacles, robot, dynamics, food and sensors.

    Derived geometry (walls, door openings, bounds) is computed from the rooms, doors and
    obstacles on demand.
    Construction validates the whole world and raises :class:`ScenarioError` naming the field.
    """

    name: str
    rooms: tuple[Room, ...]
    doors: tuple[Door, ...]
    robot: RobotSpec = field(default_factory=RobotSpec)
    dynamics: DynamicsParams = field(default_factory=DynamicsParams)
    food: FoodSpec = field(default_factory=FoodSpec)
    sensors: SensorSpec = field(default_factory=SensorSpec)
    obstacles: tuple[Obstacle, ...] = ()
    """Solid blocks inside rooms; their edges are walls (none in the paper's world)."""
    description: str = ""
    source: str | None = field(default=None, compare=False)
    """The file the scenario was read from, if any (for messages only)."""

    def __post_init__(self) -> None:
        try:
            validate(self)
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
    def room_door_sides(self) -> tuple[tuple[int, ...], ...]:
        """For each room, the side of the room each of its doors (:attr:`room_doors`) is in: an
        index into :data:`DOOR_SIDES`."""
        sides = []
        for r, doors in enumerate(self.room_doors):
            cx, cy = self.rooms[r].centre
            row = []
            for d in doors:
                o = self.door_openings[d]
                if o.orientation == "horizontal":
                    row.append(DOOR_SIDES.index("north" if o.coordinate > cy else "south"))
                else:
                    row.append(DOOR_SIDES.index("east" if o.coordinate > cx else "west"))
            sides.append(tuple(row))
        return tuple(sides)

    @cached_property
    def walls(self) -> tuple[Segment, ...]:
        """The wall segments: room boundaries merged where shared, door openings cut out, then
        each obstacle's four edges."""
        edges = [e for room in self.rooms for e in room.edges()]
        openings = [(o.orientation, o.coordinate, o.span) for o in self.door_openings]
        blocks = tuple(e for o in self.obstacles for e in o.edges())
        return wall_lines(edges, openings) + blocks

    @cached_property
    def room_boxes(self) -> np.ndarray:
        """``(rooms, 6)``: each room's ``x0, y0, x1, y1`` and centre ``cx, cy``, feet (read-only)."""
        boxes = np.array([(*r.min, *r.max, *r.centre) for r in self.rooms], dtype=np.float64)
        boxes.flags.writeable = False
        return boxes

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

    @cached_property
    def diagonal(self) -> float:
        """Length of the diagonal of :attr:`bounds`, feet: no two points of the world are
        farther apart (the door distance's upper bound)."""
        x0, y0, x1, y1 = self.bounds
        return math.hypot(x1 - x0, y1 - y0)

    def room_at(self, x: float, y: float, previous: int | None = None) -> int | None:
        """Index of the room holding ``(x, y)``; on a shared boundary, ``previous`` if it holds it.

        Returns ``None`` for a point outside every room.
        """
        room = room_at(self.room_boxes, float(x), float(y), -1 if previous is None else previous)
        return None if room < 0 else int(room)

    def inside(self, x: float, y: float) -> bool:
        """Whether a point lies in the world: in some room (doorways included), not inside an
        obstacle."""
        return self.room_at(x, y) is not None and not any(o.holds(x, y) for o in self.obstacles)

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
        from acquire_pymunk.scenario.io import scenario_to_toml

        path.write_text(scenario_to_toml(self), encoding="utf-8")
        return path

    def summary(self) -> str:
        """A short human-readable description."""
        return scenario_summary(self)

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
