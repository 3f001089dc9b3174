"""The food: where it starts, how near the robot eats it, where it reappears, and its schedule.

A :class:`FoodSpec` with ``phases`` is a task that changes within a run: for each phase's steps
the food appears only in that phase's rooms, and the robot is not told when a phase ends.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.scenario.parts import MAX_LENGTH, Point, _number, _point

__all__ = [
    "MAX_PHASES",
    "MAX_PHASE_STEPS",
    "FoodPhase",
    "FoodSpec",
    "RespawnRule",
    "food_schedule",
]


class RespawnRule(StrEnum):
    """Where food reappears once eaten."""

    ROOM_CENTRE = "room_centre"
    """At the centre of a room the robot is not in, drawn uniformly among those rooms (the paper)."""
    RANDOM_POINT = "random_point"
    """At a uniform point of a room the robot is not in, at least one robot diameter from its walls."""


MAX_PHASES = 1_000
"""The most phases a food schedule may have."""
MAX_PHASE_STEPS = 10**9
"""The longest phase of a food schedule, steps."""


def _room_names(field: str, rooms: object) -> tuple[str, ...]:
    if not isinstance(rooms, tuple | list) or not all(isinstance(r, str) for r in rooms):
        raise ConfigError(field, rooms, "must be a list of room names")
    if len(set(rooms)) != len(rooms):
        raise ConfigError(field, list(rooms), "names a room twice")
    return tuple(rooms)


@dataclass(frozen=True)
class FoodPhase:
    """One phase of a food schedule: for ``steps`` steps food appears only in ``rooms``."""

    steps: int
    """The phase's length, steps."""
    rooms: tuple[str, ...]
    """The rooms food appears in during the phase, by name, two at least."""

    def __post_init__(self) -> None:
        if isinstance(self.steps, bool) or not isinstance(self.steps, int):
            raise ConfigError("steps", self.steps, "must be a whole number of steps")
        if not 1 <= self.steps <= MAX_PHASE_STEPS:
            raise ConfigError("steps", self.steps, f"must lie in [1, {MAX_PHASE_STEPS:,}]")
        rooms = _room_names("rooms", self.rooms)
        if len(rooms) < 2:
            raise ConfigError(
                "rooms", list(rooms), "needs two rooms at least (food reappears in one the "
                "robot is not in)",
            )  # fmt: skip
        object.__setattr__(self, "rooms", rooms)


@dataclass(frozen=True)
class FoodSpec:
    """The food object, and where it appears: in ``rooms``, or, phase after phase, in the rooms
    of each of ``phases``."""

    start: Point = (5.0, 5.0)
    """Position of the first piece, feet (in a room of the first phase, if there are phases)."""
    eat_radius: float = 2.0
    """The food is eaten when the robot's centre is within this distance, feet."""
    respawn: RespawnRule = RespawnRule.ROOM_CENTRE
    """Where food reappears once eaten."""
    rooms: tuple[str, ...] = ()
    """The rooms food reappears in, by name, two at least (empty: every room). A world whose
    other rooms hold no food has rooms not worth entering."""
    phases: tuple[FoodPhase, ...] = ()
    """A schedule, cycling from the first phase at every reset: for each phase's ``steps``, food
    appears only in its ``rooms``; when a phase ends, the food moves at once to a room of the
    next (a respawn, which the observation does not announce). Empty: food is always in
    ``rooms``, which a schedule replaces."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _point("start", self.start))
        object.__setattr__(self, "rooms", _room_names("rooms", self.rooms))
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
        phases = self.phases
        if not isinstance(phases, tuple | list) or len(phases) > MAX_PHASES:
            raise ConfigError("phases", phases, f"must be a list of up to {MAX_PHASES} phases")
        for i, phase in enumerate(phases):
            if not isinstance(phase, FoodPhase):
                raise ConfigError(f"phases[{i}]", phase, "must be a FoodPhase (steps, rooms)")
        if phases and self.rooms:
            raise ConfigError(
                "phases", f"{len(phases)} phases",
                "replace food.rooms: give the rooms of each phase, or food.rooms, not both",
            )  # fmt: skip
        object.__setattr__(self, "phases", tuple(phases))

    @property
    def moving(self) -> bool:
        """Whether the food follows a schedule."""
        return bool(self.phases)

    @property
    def changes(self) -> tuple[int, ...]:
        """The steps after which the food moves, within one pass of the schedule (the first
        at ``phases[0].steps``; the pass's end is the next pass's start)."""
        ends, t = [], 0
        for phase in self.phases:
            t += phase.steps
            ends.append(t)
        return tuple(ends)


def food_schedule(
    rooms: Sequence[str], steps: int, first: str | None = None
) -> tuple[FoodPhase, ...]:
    """A schedule of ``steps``-step phases through pairs of ``rooms`` (up to :data:`MAX_PHASES`,
    none twice), each sharing no room with the one before where any unused pair can.

    Each next pair joins the rooms least used so far (ties in the rooms' order), so that food
    goes everywhere soon; ``first`` goes first (the room the first food lies in, which the
    first phase must hold).

    >>> [p.rooms for p in food_schedule("ABCD", 250_000)]
    [('A', 'B'), ('C', 'D'), ('A', 'C'), ('B', 'D'), ('A', 'D'), ('B', 'C')]
    >>> [p.rooms for p in food_schedule("ABC", 10, first="B")]
    [('B', 'A'), ('B', 'C'), ('A', 'C')]
    >>> [p.rooms for p in food_schedule("ABCDEFGHI", 10)][:5]
    [('A', 'B'), ('C', 'D'), ('E', 'F'), ('G', 'H'), ('A', 'I')]
    """
    names = list(rooms)
    if first is not None:
        names.remove(first)
        names.insert(0, first)
    n = len(names)
    counts, used, order = [0] * n, set(), []
    for _ in range(min(n * (n - 1) // 2, MAX_PHASES)):
        last = order[-1] if order else ()
        pair = _least_used_pair([r for r in range(n) if r not in last], counts, used)
        pair = pair or _least_used_pair(list(range(n)), counts, used)
        used.add(frozenset(pair))
        counts[pair[0]] += 1
        counts[pair[1]] += 1
        order.append(pair)
    return tuple(FoodPhase(steps, (names[min(p)], names[max(p)])) for p in order)


def _least_used_pair(
    rooms: list[int], counts: list[int], used: set[frozenset[int]]
) -> tuple[int, int] | None:
    """The unused pair of ``rooms`` that joins the least used ones first, or None."""
    ranked = sorted(rooms, key=lambda r: (counts[r], r))
    for k, a in enumerate(ranked):
        for b in ranked[k + 1 :]:
            if frozenset((a, b)) not in used:
                return a, b
    return None
