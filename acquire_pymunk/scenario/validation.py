"""Whole-world checks of a scenario: every error names the field and the value."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from scipy import ndimage

from acquire_pymunk._checks import check_text
from acquire_pymunk.dynamics import DynamicsParams
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.geometry import LINE_TOLERANCE
from acquire_pymunk.scenario.food import FoodSpec, RespawnRule
from acquire_pymunk.scenario.parts import (
    MAX_ROOMS,
    DoorOpening,
    Obstacle,
    Point,
    RobotSpec,
    Room,
    SensorSpec,
)

if TYPE_CHECKING:
    from acquire_pymunk.scenario.model import Scenario

__all__ = ["MAX_CHECK_CELLS", "validate"]

MAX_CHECK_CELLS = 4_000_000
"""Cells of the grid on which a world with obstacles is checked for a path to every food place
(of a quarter robot radius; a larger world with obstacles is refused, not left unchecked)."""


def validate(s: Scenario) -> None:
    """Check a whole world (raises ConfigError naming the field); called at construction."""
    _check_parts(s)
    _check_rooms(s)
    _check_doors(s)
    _check_connected(s)
    _check_obstacles(s)
    _check_robot_and_food(s)
    if s.obstacles:
        _check_reachable(s)


def _check_parts(s: Scenario) -> None:
    check_text("name", s.name, empty=False)
    check_text("description", s.description)
    for fname, kind in (
        ("robot", RobotSpec),
        ("dynamics", DynamicsParams),
        ("food", FoodSpec),
        ("sensors", SensorSpec),
    ):
        if not isinstance(getattr(s, fname), kind):
            raise ConfigError(fname, getattr(s, fname), f"must be a {kind.__name__}")
    object.__setattr__(s, "rooms", tuple(s.rooms))
    object.__setattr__(s, "doors", tuple(s.doors))
    object.__setattr__(s, "obstacles", tuple(s.obstacles))
    for i, block in enumerate(s.obstacles):
        if not isinstance(block, Obstacle):
            raise ConfigError(f"obstacles[{i}]", block, "must be an Obstacle")


def _check_rooms(s: Scenario) -> None:
    """Enough rooms, each big enough for the robot (and its food), uniquely named, apart."""
    if len(s.rooms) < 2:
        raise ConfigError(
            "rooms", len(s.rooms), "a world needs at least two rooms (food changes rooms)"
        )
    if len(s.rooms) > MAX_ROOMS:
        raise ConfigError("rooms", len(s.rooms), f"at most {MAX_ROOMS} rooms")
    diameter = 2.0 * s.robot.radius
    # random_point food keeps a robot diameter from the walls, so such rooms need two more
    need = 2.0 * diameter if s.food.respawn is RespawnRule.RANDOM_POINT else diameter
    seen: set[str] = set()
    for i, room in enumerate(s.rooms):
        if min(room.width, room.height) <= need:
            why = (
                "random_point food needs more than two robot diameters"
                if s.food.respawn is RespawnRule.RANDOM_POINT
                else "the robot needs more than its diameter"
            )
            raise ConfigError(
                f"rooms[{i}]",
                room.name,
                f"is {room.width:g} x {room.height:g} ft; {why} ({need:g} ft) in both x and y",
            )
    for i, room in enumerate(s.rooms):
        if room.name in seen:
            raise ConfigError(f"rooms[{i}].name", room.name, "room names must be unique")
        seen.add(room.name)
    for i in range(len(s.rooms)):
        for j in range(i):
            if _overlap_area(s.rooms[i], s.rooms[j]) > 0.0:
                raise ConfigError(
                    f"rooms[{i}]",
                    s.rooms[i].name,
                    f"overlaps room {s.rooms[j].name!r} (rooms may share walls, not area)",
                )


def _check_doors(s: Scenario) -> None:
    """Each door between known rooms, wide enough for the robot, apart from the others."""
    names = {room.name for room in s.rooms}
    for i, door in enumerate(s.doors):
        for name in door.rooms:
            if name not in names:
                raise ConfigError(f"doors[{i}].rooms", list(door.rooms), f"unknown room {name!r}")
    diameter = 2.0 * s.robot.radius
    openings = s.door_openings  # validates each door's place on its wall
    for i, (door, op) in enumerate(zip(s.doors, openings, strict=True)):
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


def _check_robot_and_food(s: Scenario) -> None:
    """No jump through a wall in one step; the robot starts clear of the walls; food inside."""
    diameter = 2.0 * s.robot.radius
    if s.dynamics.max_speed >= diameter:
        raise ConfigError(
            "dynamics.max_speed",
            s.dynamics.max_speed,
            f"must be below the robot's diameter {diameter:g}, "
            "or the robot could pass through a wall in one step",
        )
    sx, sy = s.robot.start
    if not s.inside(sx, sy):
        raise ConfigError(
            "robot.start", list(s.robot.start), "lies outside every room or inside an obstacle"
        )
    gap = s.clearance(sx, sy)
    if gap < s.robot.radius:
        raise ConfigError(
            "robot.start",
            list(s.robot.start),
            f"the robot (radius {s.robot.radius:g}) overlaps a wall {gap:.3g} ft away",
        )
    fx, fy = s.food.start
    if not s.inside(fx, fy):
        raise ConfigError(
            "food.start",
            list(s.food.start),
            "lies outside the world (every room) or inside an obstacle",
        )
    names = [room.name for room in s.rooms]
    unknown = [r for r in s.food.rooms if r not in names]
    if unknown:
        raise ConfigError("food.rooms", list(s.food.rooms), f"unknown room(s) {unknown}")
    if s.food.rooms and len(s.food.rooms) < 2:
        raise ConfigError(
            "food.rooms", list(s.food.rooms),
            "needs two rooms at least (food reappears in one the robot is not in)",
        )  # fmt: skip
    _check_phases(s, names)


def _check_phases(s: Scenario, names: list[str]) -> None:
    """Every phase's rooms are the world's; the first food lies in a room of the first phase."""
    for i, phase in enumerate(s.food.phases):
        unknown = [r for r in phase.rooms if r not in names]
        if unknown:
            raise ConfigError(
                f"food.phases[{i}].rooms", list(phase.rooms), f"unknown room(s) {unknown}"
            )
    if s.food.phases:
        room = s.room_at(*s.food.start)
        first = s.food.phases[0].rooms
        if room is None or s.rooms[room].name not in first:
            raise ConfigError(
                "food.start", list(s.food.start),
                f"must lie in a room of the first phase {list(first)}, where food is at the start",
            )  # fmt: skip


def _check_obstacles(s: Scenario) -> None:
    """Each block inside one room, clear of the doorways, off the places food appears."""
    if s.obstacles and s.food.respawn is RespawnRule.RANDOM_POINT:
        raise ConfigError(
            "food.respawn", s.food.respawn.value,
            "cannot be used with obstacles (the food could fall inside one); use 'room_centre'",
        )  # fmt: skip
    diameter = 2.0 * s.robot.radius
    for i, block in enumerate(s.obstacles):
        where, value = f"obstacles[{i}]", {"min": list(block.min), "max": list(block.max)}
        if not any(_holds_box(room, block) for room in s.rooms):
            raise ConfigError(where, value, "must lie inside one room (edges may touch its walls)")
        for j, op in enumerate(s.door_openings):
            gap = _box_gap(block, _opening_box(op))
            if gap < diameter:
                raise ConfigError(
                    where, value,
                    f"comes {gap:.3g} ft from the opening of doors[{j}]; an obstacle keeps a "
                    f"robot diameter ({diameter:g} ft) from every doorway",
                )  # fmt: skip
        for room in s.rooms:
            if block.holds(*room.centre):
                raise ConfigError(
                    where, value, f"covers the centre of room {room.name!r}, where food appears"
                )  # fmt: skip


def _check_reachable(s: Scenario) -> None:
    """A path for the robot from its start to within eating distance of every food place."""
    gx, gy, reached, h = _reached_cells(s)
    places = [("food.start", s.food.start)]
    if s.food.respawn is RespawnRule.ROOM_CENTRE:
        places += [(f"the centre of room {room.name!r}", room.centre) for room in s.rooms]
    for name, (fx, fy) in places:
        if not (reached & (np.hypot(gx - fx, gy - fy) < s.food.eat_radius)).any():
            raise ConfigError(
                "obstacles", len(s.obstacles),
                f"leave the robot no path from robot.start to within eating distance of "
                f"{name} (checked on a {h:g} ft grid)",
            )  # fmt: skip


def _reached_cells(s: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Cell centres ``x, y`` of a grid of a quarter robot radius, which of them the robot can
    reach from its start, and the cell size.

    A cell is free when its centre is at least a radius plus half a cell from every wall, so two
    neighbouring free cells are joined by a free straight line: a path found is one the robot
    can drive (a passage narrower than about a diameter plus two cells counts as closed)."""
    r, h = s.robot.radius, s.robot.radius / 4.0
    x0, y0, x1, y1 = s.bounds
    nx, ny = math.ceil((x1 - x0) / h), math.ceil((y1 - y0) / h)
    if nx * ny > MAX_CHECK_CELLS:
        raise ConfigError(
            "obstacles", len(s.obstacles),
            f"a world with obstacles is checked for a path to every food place on a "
            f"{h:g} ft grid, at most {MAX_CHECK_CELLS:,} cells; this one needs {nx * ny:,}",
        )  # fmt: skip
    gx, gy = np.meshgrid(x0 + h * (np.arange(nx) + 0.5), y0 + h * (np.arange(ny) + 0.5),
                         indexing="ij")  # fmt: skip
    near = np.empty(gx.size)
    flat_x, flat_y = gx.ravel(), gy.ravel()
    for lo in range(0, gx.size, 50_000):  # chunks of (cells, walls) distances
        cut = slice(lo, lo + 50_000)
        near[cut] = s.wall_set.distances(flat_x[cut, None], flat_y[cut, None]).min(axis=1)
    free = near.reshape(gx.shape) >= r + h / 2.0
    inside = np.zeros(gx.shape, dtype=bool)
    for room in s.rooms:
        inside |= _in_box(gx, gy, room.min, room.max, closed=True)
    for block in s.obstacles:
        inside &= ~_in_box(gx, gy, block.min, block.max, closed=False)
    free &= inside
    labels, _ = ndimage.label(free)
    sx, sy = s.robot.start
    seeds = np.unique(labels[free & (np.hypot(gx - sx, gy - sy) <= 2.0 * h)])
    return gx, gy, np.isin(labels, seeds[seeds > 0]), h


def _in_box(gx: np.ndarray, gy: np.ndarray, lo: Point, hi: Point, closed: bool) -> np.ndarray:
    if closed:
        return (gx >= lo[0]) & (gx <= hi[0]) & (gy >= lo[1]) & (gy <= hi[1])
    return (gx > lo[0]) & (gx < hi[0]) & (gy > lo[1]) & (gy < hi[1])


def _holds_box(room: Room, block: Obstacle) -> bool:
    return all(
        room.min[k] - LINE_TOLERANCE <= block.min[k]
        and block.max[k] <= room.max[k] + LINE_TOLERANCE
        for k in (0, 1)
    )


def _opening_box(op: DoorOpening) -> tuple[tuple[float, float], tuple[float, float]]:
    lo, hi = op.span
    if op.orientation == "vertical":
        return (op.coordinate, lo), (op.coordinate, hi)
    return (lo, op.coordinate), (hi, op.coordinate)


def _box_gap(block: Obstacle, box: tuple[tuple[float, float], tuple[float, float]]) -> float:
    """Euclidean distance between two axis-aligned boxes (0 where they touch or overlap)."""
    (ax0, ay0), (ax1, ay1) = box
    dx = max(block.min[0] - ax1, ax0 - block.max[0], 0.0)
    dy = max(block.min[1] - ay1, ay0 - block.max[1], 0.0)
    return math.hypot(dx, dy)


def _check_connected(s: Scenario) -> None:
    parent = list(range(len(s.rooms)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for op in s.door_openings:
        parent[find(op.rooms[0])] = find(op.rooms[1])
    root = find(0)
    cut = [r.name for i, r in enumerate(s.rooms) if find(i) != root]
    if cut:
        raise ConfigError(
            "doors",
            len(s.doors),
            f"the rooms are not all connected by doors: {cut} cannot be reached from "
            f"{s.rooms[0].name!r}",
        )


def _overlap_area(a: Room, b: Room) -> float:
    w = min(a.max[0], b.max[0]) - max(a.min[0], b.min[0])
    h = min(a.max[1], b.max[1]) - max(a.min[1], b.min[1])
    if w <= LINE_TOLERANCE or h <= LINE_TOLERANCE:
        return 0.0
    return w * h
