"""Whole-world checks of a scenario: every error names the field and the value."""

from __future__ import annotations

from typing import TYPE_CHECKING

from acquire_pymunk._checks import check_text
from acquire_pymunk.dynamics import DynamicsParams
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.geometry import LINE_TOLERANCE
from acquire_pymunk.scenario.parts import (
    MAX_ROOMS,
    FoodSpec,
    RespawnRule,
    RobotSpec,
    Room,
    SensorSpec,
)

if TYPE_CHECKING:
    from acquire_pymunk.scenario.model import Scenario

__all__ = ["validate"]


def validate(s: Scenario) -> None:
    """Check a whole world (raises ConfigError naming the field); called at construction."""
    _check_parts(s)
    _check_rooms(s)
    _check_doors(s)
    _check_connected(s)
    _check_robot_and_food(s)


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
        raise ConfigError("robot.start", list(s.robot.start), "lies outside every room")
    gap = s.clearance(sx, sy)
    if gap < s.robot.radius:
        raise ConfigError(
            "robot.start",
            list(s.robot.start),
            f"the robot (radius {s.robot.radius:g}) overlaps a wall {gap:.3g} ft away",
        )
    fx, fy = s.food.start
    if not s.inside(fx, fy):
        raise ConfigError("food.start", list(s.food.start), "lies outside the world")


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
