"""Macro-actions as options: a subgoal over the observation and the macro's own action values.

A macro is available where its subgoal does not hold (and inside its initiation set, for the
hand-coded doorway macros); it runs its own greedy policy over primitives, gets a pseudo-reward of +1
on reaching the subgoal, and ends there or after ``timeout`` steps. All macros share one smaller
tile coding; their weights are stacked ``(macros, features, primitives)`` so that every macro
learns off-policy from every primitive transition in one compiled update, and their records
(runs, successes) live beside them, where the compiled step keeps them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, NamedTuple, Protocol, get_args, runtime_checkable

import numpy as np

from acquire_pymunk._checks import check_choice
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.kernels import records as R
from acquire_pymunk.learning.kernels.macros import macro_status, subgoal_status
from acquire_pymunk.learning.kernels.values import bank_values
from acquire_pymunk.scenario import DOOR_SIDES, SIDE_NAMES, needs_side_sensors

if TYPE_CHECKING:
    from acquire_pymunk.scenario import Scenario

__all__ = [
    "BandSubgoal",
    "DoorwaySubgoal",
    "MacroBank",
    "MacroRecord",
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


class MacroRecord:
    """What an experiment keeps of a macro: its name, when it was made, its runs and successes.

    While the macro is in a bank, its counts are the bank's (``MacroBank.stats``, which the
    compiled step keeps); a record taken out of the bank (a dropped macro, the end of a run)
    keeps a copy.
    """

    def __init__(self, name: str, created_at: int = 0, extra: dict | None = None) -> None:
        self.name = name
        self.created_at = created_at
        """Agent step at which the macro was created (0 for given macros)."""
        self.extra: dict = {} if extra is None else extra
        self._bank: MacroBank | None = None
        self._slot = -1
        self._own = [0, 0, 1.0]

    def _get(self, row: int, floats: bool = False) -> float:
        if self._bank is None:
            return self._own[2 if floats else row]
        table = self._bank.stats.floats if floats else self._bank.stats.ints
        return table[row, self._slot]

    def _set(self, row: int, value: int) -> None:
        if self._bank is None:
            self._own[row] = value
        else:
            self._bank.stats.ints[row, self._slot] = value

    @property
    def executions(self) -> int:
        """Times the macro was started."""
        return int(self._get(R.MS_EXECUTIONS))

    @executions.setter
    def executions(self, value: int) -> None:
        self._set(R.MS_EXECUTIONS, value)

    @property
    def successes(self) -> int:
        """Times it ended by reaching its subgoal."""
        return int(self._get(R.MS_SUCCESSES))

    @successes.setter
    def successes(self, value: int) -> None:
        self._set(R.MS_SUCCESSES, value)

    @property
    def recent_success(self) -> float:
        """An exponential average of whether its last ~10 runs reached the subgoal."""
        return float(self._get(R.MS_RECENT, floats=True))

    def detach(self) -> MacroRecord:
        """Keep a copy of the counts and leave the bank (the record then no longer changes)."""
        self._own = [self.executions, self.successes, self.recent_success]
        self._bank, self._slot = None, -1
        return self

    def __repr__(self) -> str:
        return (
            f"MacroRecord({self.name!r}, created_at={self.created_at}, "
            f"executions={self.executions}, successes={self.successes})"
        )


def _zeros_like_grown(a: np.ndarray, columns: int) -> np.ndarray:
    grown = np.zeros((*a.shape[:-1], columns), dtype=a.dtype)
    grown[..., : a.shape[-1]] = a
    return grown


class MacroBank:
    """The macros' own action values, subgoals and records, one column (or slot) per macro.

    Args:
        size: number of features of the macros' tile coding.
        n_primitives: number of primitive actions.
        n_active: active features per state of that coding (one per tiling).
        capacity: macros to reserve memory for.
        by_entry: per tiling, the observation entries it reads, for a coding whose macros each
            read only the tiling over their subgoal's entry (``tiles.FeatureSpec.by_entry``);
            default: every macro reads every tiling.
    """

    def __init__(
        self,
        size: int,
        n_primitives: int,
        n_active: int,
        capacity: int = 0,
        by_entry: tuple[tuple[int, ...], ...] | None = None,
    ) -> None:
        self.size = size
        self.n_primitives = n_primitives
        self.n_active = n_active
        self.by_entry = by_entry
        # reserved up front: growing copies every macro's table (np.zeros maps pages lazily)
        self._w = np.zeros((capacity, size, n_primitives))
        self._used = 0  # slots below this may hold a removed macro's weights; above, still zero
        self.subgoals: list[Subgoal] = []
        self.records: list[MacroRecord] = []
        self.subgoal_codes = _tables([], capacity)
        """Every macro's subgoal as the compiled step tests it: ``(integers, floats)``, one
        column per macro (rows ``records.SG_*``), kept in column order with the weights."""
        n = max(1, capacity)
        self.stats = R.MacroStats(
            np.zeros((R.N_MS_INT, n), dtype=np.int64), np.zeros((R.N_MS_FLOAT, n))
        )
        """Every macro's record (rows ``records.MS_*``), kept by the compiled step."""

    @property
    def w(self) -> np.ndarray:
        """The current macros' weights, ``(macros, features, primitives)`` (a view)."""
        return self._w[: len(self.subgoals)]

    def __len__(self) -> int:
        return len(self.subgoals)

    def add(self, subgoal: Subgoal, created_at: int = 0) -> int:
        """Add a macro with all-zero values and an empty record; return its index.

        Raises:
            ConfigError: for a subgoal without a :meth:`~Subgoal.code` (the compiled step could
                not test it, and would silently never use its Python methods), or whose code
                names a kind or initiation the compiled test does not know.
        """
        code = getattr(subgoal, "code", None)
        if not callable(code):
            raise ConfigError(
                "subgoal", type(subgoal).__name__,
                "has no code(): describe it as a BandSubgoal, DoorwaySubgoal or ClusterSubgoal "
                "(the macros' status is computed in the compiled step)",
            )  # fmt: skip
        c = code()
        _check_code(c)
        n = len(self.subgoals)
        if n == len(self._w):
            grown = np.zeros((max(1, 2 * n), self.size, self.n_primitives))
            grown[:n] = self._w[:n]
            self._w = grown
        if n == self.stats.ints.shape[1]:
            cols = 2 * n
            self.subgoal_codes = tuple(_zeros_like_grown(t, cols) for t in self.subgoal_codes)
            self.stats = R.MacroStats(*(_zeros_like_grown(t, cols) for t in self.stats))
        _write(*self.subgoal_codes, n, c, self.tilings(c))
        self.stats.ints[:, n] = 0
        self.stats.floats[R.MS_RECENT, n] = 1.0  # the benefit of the doubt
        if n < self._used:  # zeroing a fresh slot would make all its pages resident
            self._w[n] = 0.0
        self._used = max(self._used, n + 1)
        self.subgoals.append(subgoal)
        record = MacroRecord(subgoal.name, created_at)
        record._bank, record._slot = self, n
        self.records.append(record)
        return n

    def rebuild_codes(self, by_entry: tuple[tuple[int, ...], ...] | None) -> None:
        """The subgoal tables again from the subgoals (a loaded bank's are never read)."""
        self.by_entry = by_entry
        cols = self.stats.ints.shape[1]
        self.subgoal_codes = _tables([], cols)
        for m, sg in enumerate(self.subgoals):
            c = sg.code()
            _write(*self.subgoal_codes, m, c, self.tilings(c))

    def tilings(self, code: SubgoalCode) -> tuple[int, int]:
        """The tilings ``first..last-1`` the own values of a macro with subgoal ``code`` read:
        with ``by_entry``, the one tiling over a band's entry; else (and for a subgoal whose entry
        is in no tiling, or in several) every one."""
        if self.by_entry is not None and code.kind == R.KIND_BAND:
            over = [t for t, entries in enumerate(self.by_entry) if code.value_index in entries]
            if len(over) == 1:
                return over[0], over[0] + 1
        return 0, self.n_active

    def remove(self, index: int) -> MacroRecord:
        """Drop a macro; return its record, detached (holding its counts)."""
        n = len(self.subgoals)
        record = self.records[index].detach()
        self._w[index : n - 1] = self._w[index + 1 : n]
        for table in (*self.subgoal_codes, *self.stats):
            table[:, index : n - 1] = table[:, index + 1 : n].copy()
        del self.subgoals[index]
        del self.records[index]
        for later in self.records[index:]:
            later._slot -= 1
        return record

    def status(self, obs: np.ndarray, current: int = -1) -> np.ndarray:
        """Per macro, ``(may start here, subgoal reached)`` in ``obs`` (rows of a ``(2, n)``
        array), by the compiled step's test; ``current`` is the observation's cluster."""
        n = len(self.subgoals)
        out = np.zeros((2, n), dtype=np.bool_)
        obs = np.ascontiguousarray(obs, dtype=np.float64)
        macro_status(obs, int(current), *self.subgoal_codes, n, out)
        return out

    def reached(self, obs: np.ndarray, current: int = -1) -> np.ndarray:
        """Per macro, whether its subgoal holds."""
        return self.status(obs, current)[1]

    def available(self, obs: np.ndarray, current: int = -1) -> np.ndarray:
        """Per macro, whether it may start here."""
        return self.status(obs, current)[0]

    def values(self, idx: np.ndarray) -> np.ndarray:
        """``(macros, primitives)`` values in the state with active features ``idx``."""
        m = len(self.subgoals)
        idx = np.ascontiguousarray(idx, dtype=np.int64)
        return bank_values(self._w, idx, self.subgoal_codes[0], m, np.empty((m, self.n_primitives)))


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
