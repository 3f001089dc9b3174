"""The parts of a scenario: rooms, doors, obstacles, robot and sensors, each validated at
construction (the food's are ``scenario.food``'s).

The package's limits on worlds (``MAX_*``) live here; the README's "Bad input" lists them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from acquire_pymunk.dynamics import TWO_PI
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.geometry import Interval, Orientation, Segment

__all__ = [
    "COMPASS_NAMES",
    "COMPASS_RANGES",
    "DOOR_SIDES",
    "MAX_COORDINATE",
    "MAX_LENGTH",
    "MAX_ROOMS",
    "MAX_SONARS",
    "SIDE_NAMES",
    "Door",
    "DoorOpening",
    "Layout",
    "Obstacle",
    "Point",
    "RobotSpec",
    "Room",
    "SensorSpec",
    "needs_compass",
    "needs_side_sensors",
]

Point = tuple[float, float]
Layout = Literal["row", "grid"]


MAX_COORDINATE = 10_000.0
"""Feet: every coordinate of a world lies in [-MAX_COORDINATE, MAX_COORDINATE] (so sizes,
squared distances and the 1 ft analysis grid stay finite and small)."""

MAX_LENGTH = 2 * MAX_COORDINATE
"""Feet: the largest range or radius (sonar range, food range, eat radius, robot radius)."""

MAX_ROOMS = 256
"""Rooms in one world (wall derivation compares every pair)."""

DOOR_SIDES = ("east", "north", "west", "south")
"""The sides of a room, in the order the side sensors report them (``SensorSpec.door_sides``)."""
SIDE_NAMES = tuple(f"door_{side}_{q}" for side in DOOR_SIDES for q in ("distance", "bearing"))
"""The side sensors' observation entries: per side, distance then bearing."""
COMPASS_RANGES = tuple(f"range_{side}" for side in DOOR_SIDES)
"""The compass's ranges (``SensorSpec.compass``): the distance to the nearest wall due east,
north, west and south."""
COMPASS_NAMES = (*COMPASS_RANGES, "heading")
"""The compass's observation entries: its ranges, then the heading."""


def needs_side_sensors(field: str, value: object) -> ConfigError:
    """The error for an option that needs the side sensors on a robot without them."""
    return ConfigError(field, value, "needs a robot with side sensors (sensors.door_sides = true)")


def needs_compass(field: str, value: object) -> ConfigError:
    """The error for an option that needs the compass on a robot without one."""
    return ConfigError(field, value, "needs a robot with a compass (sensors.compass = true)")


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


def _check_corners(box: Room | Obstacle) -> None:
    """A rectangle's ``min`` and ``max`` corners: points, ``max`` beyond ``min`` in x and y."""
    object.__setattr__(box, "min", _point("min", box.min))
    object.__setattr__(box, "max", _point("max", box.max))
    if box.max[0] <= box.min[0] or box.max[1] <= box.min[1]:
        raise ConfigError(
            "max", box.max, f"must exceed min {box.min} in both x and y (sizes are positive)"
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
        _check_corners(self)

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
class Obstacle:
    """A solid axis-aligned block inside a room (a pillar, a screen, a partition); ``min``/``max``
    are opposite corners, in feet. Its four edges are walls like any other."""

    min: Point
    max: Point

    def __post_init__(self) -> None:
        _check_corners(self)

    def holds(self, x: float, y: float) -> bool:
        """Whether the point lies strictly inside the block (its edges are the walls)."""
        return self.min[0] < x < self.max[0] and self.min[1] < y < self.max[1]

    def edges(self) -> tuple[Segment, ...]:
        """The block's four edges: bottom, top, left, right."""
        (x0, y0), (x1, y1) = self.min, self.max
        return (
            Segment(x0, y0, x1, y0),
            Segment(x0, y1, x1, y1),
            Segment(x0, y0, x0, y1),
            Segment(x1, y0, x1, y1),
        )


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
class SensorSpec:
    """The robot's sensors."""

    sonar_bearings_deg: tuple[float, ...] = (0.0, 30.0, -30.0, -135.0, 135.0)
    """Sonar bearings relative to the heading, degrees in (−180, 180], positive to the left."""
    sonar_range: float = 30.0
    """Sonar readings are capped at this distance, feet."""
    food_range: float = 10.0
    """The food is visible within this distance of the robot's centre, feet."""
    door_sides: bool = False
    """Whether the robot also senses each side of its room (east, north, west, south): the
    distance and bearing of the nearest doorway on that side (``task``'s table). The paper's
    robot does not: it senses only the nearest doorway, which cannot tell a room's doors apart."""
    compass: bool = False
    """Whether the robot also has a compass and a compass-steadied range finder: the distance to
    the nearest wall (obstacles included) due east, north, west and south, capped at
    ``sonar_range``, and its heading. The ranges read the same whatever the heading, so a
    place, not a view, is what they tell (the paper's sonars turn with the robot)."""
    came_from: bool = False
    """Whether the robot also remembers the room it was in before this one (``came_from``, its
    start room until it first leaves it): one step of memory, so that a choice made room by
    room can go on through a world rather than back the way it came."""

    def __post_init__(self) -> None:
        for name in ("door_sides", "compass", "came_from"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(name, getattr(self, name), "must be true or false")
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
