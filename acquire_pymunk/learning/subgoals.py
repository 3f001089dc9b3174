"""Subgoals of macros: a region of the observation a macro tries to reach, and where it may
start, as the compiled step tests them (``kernels.macros.subgoal_status``): bands of one entry
(the discovered heading-free subgoals, their controls) and the hand-coded doorways. A subgoal is
described by its :class:`SubgoalCode`; the macros' values and records are ``learning.options``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, NamedTuple, Protocol, get_args, runtime_checkable

import numpy as np

from acquire_pymunk._checks import check_choice
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.kernels import records as R
from acquire_pymunk.learning.kernels.macros import subgoal_status
from acquire_pymunk.scenario import DOOR_SIDES, SIDE_NAMES, needs_side_sensors

if TYPE_CHECKING:
    from acquire_pymunk.scenario import Scenario

__all__ = [
    "DOORWAY_INITIATIONS",
    "INITIATIONS",
    "BandSubgoal",
    "DoorwayInitiation",
    "DoorwayMacros",
    "DoorwaySubgoal",
    "Initiation",
    "Subgoal",
    "SubgoalCode",
    "doorway_subgoals",
]

Initiation = R.Initiation
"""Where a band macro may start (``BandSubgoal.initiation``)."""


DoorwayMacros = Literal["room", "sides", "sides_shared"]
"""Which hand-coded doorway macros there are (``LearningConfig.doorway_macros``)."""


DoorwayInitiation = Literal["room", "outside"]
"""Where a hand-coded doorway macro may start (``DoorwaySubgoal.initiation``)."""


INITIATIONS: tuple[str, ...] = get_args(Initiation)


DOORWAY_INITIATIONS: tuple[str, ...] = get_args(DoorwayInitiation)


class SubgoalCode(NamedTuple):
    """A subgoal as the compiled step tests it (``kernels.macros.subgoal_status``)."""

    kind: int
    """``records.KIND_CLUSTER`` or ``records.KIND_BAND`` (a ``SubgoalKind``'s code)."""
    cluster: int = -1
    """The subgoal cluster (cluster kind; kept as provenance by discovered band subgoals)."""
    room: int = -1
    """The room the band holds in (band kind, with ``room_index``)."""
    room_index: int = -1
    """Position of ``room`` in the observation, or -1: any room."""
    value_index: int = 0
    """Position in the observation of the entry the band bounds."""
    initiation: int = 0
    """Where the macro may start: ``records.INIT_ANYWHERE`` (wherever its subgoal does not
    hold), ``INIT_ROOM`` (only inside ``room``), ``INIT_OUTSIDE`` (only outside it) or
    ``INIT_SENSED`` (only where ``obs[value_index] < sensed``) or ``INIT_ROOMS`` (only in the
    rooms of ``rooms``)."""
    low: float = 0.0
    high: float = 0.0
    """The band: ``low ≤ obs[value_index] ≤ high`` (empty when ``low > high``: never reached)."""
    sensed: float = math.inf
    """For ``INIT_SENSED``: the reading of the entry's sensor where it sees nothing (its
    declared upper bound)."""
    rooms: int = 0
    """For ``INIT_ROOMS``: the rooms the macro may start in, bit ``r`` for room ``r``."""


@runtime_checkable
class Subgoal(Protocol):
    """A region of sensory space a macro tries to reach, described for the compiled step.

    Every macro's status is computed each step by ``kernels.macros.subgoal_status`` from
    :meth:`code`; a subgoal kind is a :class:`SubgoalCode` (``reached``/``available`` are for
    analysis and run the same compiled test).
    """

    name: str

    def code(self) -> SubgoalCode:
        """The subgoal as the compiled step tests it."""
        ...


class _Compiled:
    """``reached``/``available`` of a subgoal, by the compiled test the agents run."""

    def _status(self, obs: np.ndarray, current: int = -1) -> tuple[bool, bool]:
        sg_i, sg_f = _tables([self.code()])  # type: ignore[attr-defined]
        obs = np.ascontiguousarray(obs, dtype=np.float64)
        available, reached = subgoal_status(obs, current, sg_i, sg_f, 0)
        return bool(available), bool(reached)

    def reached(self, obs: np.ndarray) -> bool:
        """Whether the observation lies in the subgoal region."""
        return self._status(obs)[1]

    def available(self, obs: np.ndarray) -> bool:
        """Whether the macro may start here (at least: the subgoal does not hold)."""
        return self._status(obs)[0]


@dataclass(frozen=True)
class BandSubgoal(_Compiled):
    """Reach ``low ≤ obs[value_index] ≤ high`` (in room ``room`` if ``room_index ≥ 0``).

    The heading-free subgoals: a band of one entry that does not turn with the robot (the door
    distance), within a room. ``low > high`` is a band no observation is in (the controls'
    unreachable subgoals).
    """

    name: str
    value_index: int
    low: float
    high: float
    room_index: int = -1
    room: int = -1
    initiation: Initiation = "anywhere"
    """Where the macro may start: wherever the band does not hold, only inside ``room`` or
    only outside it (these two need a room), or (``sensed``) only where the entry reads below
    :attr:`sensed`."""
    cluster: int = -1
    """The cluster the subgoal was derived from (-1: none), kept for the records."""
    sensed: float = math.inf
    """With ``initiation = "sensed"``: the entry's reading where its sensor sees nothing (its
    declared upper bound; e.g. the side sensors' reading for a side without a doorway)."""
    start_rooms: tuple[int, ...] = ()
    """With ``initiation = "rooms"``: the rooms the macro may start in (numbers from 0 to
    ``MAX_ROOMS_SET``; e.g. those the robot was seen to come into ``room`` from)."""

    def __post_init__(self) -> None:
        R.switch_code("initiation", self.initiation, Initiation)
        if self.initiation in ("room", "outside", "rooms") and self.room_index < 0:
            raise ConfigError("initiation", self.initiation, "needs a room (room_index >= 0)")
        if (self.initiation == "rooms") != bool(self.start_rooms):
            raise ConfigError(
                "start_rooms", self.start_rooms,
                "are given with initiation = 'rooms', and only then (one room at least)",
            )  # fmt: skip
        bad = [r for r in self.start_rooms if not 0 <= r <= R.MAX_ROOMS_SET]
        if bad:
            raise ConfigError("start_rooms", bad, f"must be rooms 0..{R.MAX_ROOMS_SET}")

    def code(self) -> SubgoalCode:
        """The band as the compiled step tests it."""
        return SubgoalCode(
            R.KIND_BAND, self.cluster, self.room, self.room_index, self.value_index,
            R.switch_code("initiation", self.initiation, Initiation), float(self.low),
            float(self.high), float(self.sensed), sum(1 << int(r) for r in set(self.start_rooms)),
        )  # fmt: skip


@dataclass(frozen=True)
class DoorwaySubgoal(_Compiled):
    """Reach the doorway of room ``room``: ``door_distance ≤ radius`` while in that room.

    The macro may start anywhere in that room outside the doorway region, as in the earlier
    hand-coded macro work (one "go to the doorway" macro per room).
    """

    room: int
    radius: float
    room_index: int
    """Position of ``room`` in the observation."""
    door_distance_index: int
    """Position of ``door_distance`` in the observation."""
    name: str = ""
    initiation: DoorwayInitiation = "room"
    """Where the macro may start: in its room (the earlier work's) or in the other rooms."""

    def __post_init__(self) -> None:
        R.switch_code("initiation", self.initiation, DoorwayInitiation)

    def code(self) -> SubgoalCode:
        """A band ``door_distance ∈ [−∞, radius]`` in the room, started only inside it (or
        only outside it)."""
        return SubgoalCode(
            R.KIND_BAND, -1, self.room, self.room_index, self.door_distance_index,
            R.switch_code("initiation", self.initiation, Initiation), -math.inf,
            float(self.radius),
        )  # fmt: skip


def _tables(codes: list[SubgoalCode], capacity: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The integer and float tables of ``codes`` (one column per subgoal)."""
    n = max(1, capacity, len(codes))
    sg_i = np.zeros((R.N_SG_INT, n), dtype=np.int64)
    sg_f = np.zeros((R.N_SG_FLOAT, n))
    for m, c in enumerate(codes):
        _write(sg_i, sg_f, m, c, (0, 1))
    return sg_i, sg_f


def _write(
    sg_i: np.ndarray, sg_f: np.ndarray, m: int, c: SubgoalCode, tilings: tuple[int, int]
) -> None:
    sg_i[:, m] = (c.kind, c.cluster, c.room, c.room_index, c.value_index, c.initiation, *tilings,
                  c.rooms)  # fmt: skip
    sg_f[:, m] = (c.low, c.high, c.sensed)


def _check_code(c: SubgoalCode) -> None:
    if c.kind not in (R.KIND_CLUSTER, R.KIND_BAND):
        raise ConfigError("subgoal kind", c.kind, f"must be one of {list(get_args(R.SubgoalKind))}")
    if c.initiation not in (R.INIT_ANYWHERE, R.INIT_ROOM, R.INIT_OUTSIDE, R.INIT_SENSED,
                            R.INIT_ROOMS):  # fmt: skip
        raise ConfigError("subgoal initiation", c.initiation, f"must be one of {list(INITIATIONS)}")


def doorway_subgoals(
    scenario: Scenario,
    names: tuple[str, ...],
    radius: float,
    initiation: DoorwayInitiation = "room",
    macros: DoorwayMacros = "room",
) -> list[Subgoal]:
    """One "reach the doorway of this room" subgoal per room (the hand-coded macros), started
    in the room or (``outside``) from the other rooms; with ``macros = "sides"``, one per
    doorway of each room, "reach the doorway on this side" (side sensors needed); with
    ``sides_shared``, one per side for every room, "reach the doorway on this side of the room
    I am in", which may start where the room has one (``initiation`` does not apply)."""
    check_choice("doorway_macros", macros, DoorwayMacros)
    if macros != "room" and SIDE_NAMES[0] not in names:
        raise needs_side_sensors("doorway_macros", macros)
    if macros == "sides_shared":
        return _shared_side_subgoals(scenario, names, radius)
    targets = [  # (room, the distance entry, the macro's name)
        (r, "door_distance", f"doorway-{room.name}") if macros == "room" else
        (r, SIDE_NAMES[2 * side], f"doorway-{room.name}-{DOOR_SIDES[side]}")
        for r, room in enumerate(scenario.rooms)
        for side in (sorted(set(scenario.room_door_sides[r])) if macros == "sides" else [0])
    ]  # fmt: skip
    return [
        DoorwaySubgoal(room=r, radius=radius, room_index=names.index("room"),
                       door_distance_index=names.index(entry), name=name, initiation=initiation)
        for r, entry, name in targets
    ]  # fmt: skip


def _shared_side_subgoals(
    scenario: Scenario, names: tuple[str, ...], radius: float
) -> list[Subgoal]:
    """Per side that some room has a doorway on: ``side distance ≤ radius`` in any room, started
    where the side's sensor sees a doorway (below its declared bound, the world's diagonal)."""
    sides = sorted({k for doors in scenario.room_door_sides for k in doors})
    return [
        BandSubgoal(f"doorway-{DOOR_SIDES[k]}", names.index(SIDE_NAMES[2 * k]), -math.inf,
                    float(radius), initiation="sensed", sensed=scenario.diagonal)
        for k in sides
    ]  # fmt: skip
