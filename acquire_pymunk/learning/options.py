"""Macro-actions as options: a subgoal over the observation and the macro's own action values.

A macro is available where its subgoal does not hold (and inside its initiation set, for the
hand-coded doorway macros); it runs its own greedy policy over primitives, gets a pseudo-reward of +1
on reaching the subgoal, and ends there or after ``timeout`` steps (SPEC §6). All macros share one
smaller tile coding; their weights are stacked ``(macros, features, primitives)`` so that every
macro learns off-policy from every primitive transition in one vectorised update.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, NamedTuple, Protocol, get_args, runtime_checkable

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning import _kernels

__all__ = ["BandSubgoal", "DoorwaySubgoal", "MacroBank", "MacroRecord", "Subgoal", "SubgoalCode"]


Initiation = Literal["anywhere", "room", "outside"]
"""Where a band macro may start (``BandSubgoal.initiation``)."""
DoorwayInitiation = Literal["room", "outside"]
"""Where a hand-coded doorway macro may start (``DoorwaySubgoal.initiation``)."""
INITIATIONS: tuple[str, ...] = get_args(Initiation)
DOORWAY_INITIATIONS: tuple[str, ...] = get_args(DoorwayInitiation)
_INITIATION = dict(
    zip(
        INITIATIONS,
        (_kernels.INIT_ANYWHERE, _kernels.INIT_ROOM, _kernels.INIT_OUTSIDE),
        strict=True,
    )
)


class SubgoalCode(NamedTuple):
    """A subgoal as the compiled step tests it (``_kernels.subgoal_status``)."""

    kind: int
    """``_kernels.KIND_CLUSTER`` or ``_kernels.KIND_BAND``."""
    cluster: int = -1
    """The subgoal cluster (cluster kind; kept as provenance by discovered band subgoals)."""
    room: int = -1
    """The room the band holds in (band kind, with ``room_index``)."""
    room_index: int = -1
    """Position of ``room`` in the observation, or -1: any room."""
    value_index: int = 0
    """Position in the observation of the entry the band bounds."""
    initiation: int = 0
    """Where the macro may start: ``_kernels.INIT_ANYWHERE`` (wherever its subgoal does not
    hold), ``INIT_ROOM`` (only inside ``room``) or ``INIT_OUTSIDE`` (only outside it)."""
    low: float = 0.0
    high: float = 0.0
    """The band: ``low ≤ obs[value_index] ≤ high`` (empty when ``low > high``: never reached)."""


@runtime_checkable
class Subgoal(Protocol):
    """A region of sensory space a macro tries to reach, described for the compiled step.

    Every macro's status is computed each step by ``_kernels.subgoal_status`` from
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
        available, reached = _kernels.subgoal_status(obs, current, sg_i, sg_f, 0)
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
    only outside it (these two need a room)."""
    cluster: int = -1
    """The cluster the subgoal was derived from (-1: none), kept for the records."""

    def __post_init__(self) -> None:
        if self.initiation not in INITIATIONS:
            raise ConfigError("initiation", self.initiation, f"must be one of {list(INITIATIONS)}")
        if self.initiation != "anywhere" and self.room_index < 0:
            raise ConfigError("initiation", self.initiation, "needs a room (room_index >= 0)")

    def code(self) -> SubgoalCode:
        """The band as the compiled step tests it."""
        return SubgoalCode(
            _kernels.KIND_BAND, self.cluster, self.room, self.room_index, self.value_index,
            _INITIATION[self.initiation], float(self.low), float(self.high),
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
        if self.initiation not in DOORWAY_INITIATIONS:
            raise ConfigError(
                "initiation", self.initiation, f"must be one of {list(DOORWAY_INITIATIONS)}"
            )

    def code(self) -> SubgoalCode:
        """A band ``door_distance ∈ [−∞, radius]`` in the room, started only inside it (or
        only outside it)."""
        return SubgoalCode(
            _kernels.KIND_BAND, -1, self.room, self.room_index, self.door_distance_index,
            _INITIATION[self.initiation], -math.inf, float(self.radius),
        )  # fmt: skip


_NO_POTENTIAL = np.zeros((2, 1))
"""``bank_learn``'s potentials where no shaping is asked for (it reads none)."""


def _tables(codes: list[SubgoalCode], capacity: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The integer and float tables of ``codes`` (one column per subgoal)."""
    n = max(1, capacity, len(codes))
    sg_i = np.zeros((_kernels.N_SG_INT, n), dtype=np.int64)
    sg_f = np.zeros((_kernels.N_SG_FLOAT, n))
    for m, c in enumerate(codes):
        _write(sg_i, sg_f, m, c)
    return sg_i, sg_f


def _write(sg_i: np.ndarray, sg_f: np.ndarray, m: int, c: SubgoalCode) -> None:
    sg_i[:, m] = (c.kind, c.cluster, c.room, c.room_index, c.value_index, c.initiation)
    sg_f[:, m] = (c.low, c.high)


@dataclass
class MacroRecord:
    """What an experiment keeps of a macro."""

    name: str
    created_at: int
    """Agent step at which the macro was created (0 for given macros)."""
    executions: int = 0
    """Times the macro was started."""
    successes: int = 0
    """Times it ended by reaching its subgoal."""
    extra: dict = field(default_factory=dict)


class MacroBank:
    """The macros' own action values, stacked for vectorised off-policy learning.

    Args:
        size: number of features of the macros' tile coding.
        n_primitives: number of primitive actions.
        n_active: active features per state of that coding.
    """

    def __init__(
        self,
        size: int,
        n_primitives: int,
        n_active: int,
        capacity: int = 0,
    ) -> None:
        self.size = size
        self.n_primitives = n_primitives
        self.n_active = n_active
        # reserved up front: growing copies every macro's table (np.zeros maps pages lazily)
        self._w = np.zeros((capacity, size, n_primitives))
        self._used = 0  # slots below this may hold a removed macro's weights; above, still zero
        self.subgoals: list[Subgoal] = []
        self.records: list[MacroRecord] = []
        self.subgoal_codes = _tables([], capacity)
        """Every macro's subgoal as the compiled step tests it: ``(integers, floats)``, one
        column per macro (rows ``_kernels.SG_*``), kept in column order with the weights."""

    @property
    def w(self) -> np.ndarray:
        """The current macros' weights, ``(macros, features, primitives)`` (a view)."""
        return self._w[: len(self.subgoals)]

    def __len__(self) -> int:
        return len(self.subgoals)

    def add(self, subgoal: Subgoal, created_at: int = 0) -> int:
        """Add a macro with all-zero values; return its index.

        Raises:
            ConfigError: for a subgoal without a :meth:`~Subgoal.code` (the compiled step could
                not test it, and would silently never use its Python methods).
        """
        code = getattr(subgoal, "code", None)
        if not callable(code):
            raise ConfigError(
                "subgoal", type(subgoal).__name__,
                "has no code(): describe it as a BandSubgoal, DoorwaySubgoal or ClusterSubgoal "
                "(the macros' status is computed in the compiled step)",
            )  # fmt: skip
        n = len(self.subgoals)
        if n == len(self._w):
            grown = np.zeros((max(1, 2 * n), self.size, self.n_primitives))
            grown[:n] = self._w[:n]
            self._w = grown
        sg_i, sg_f = self.subgoal_codes
        if n == sg_i.shape[1]:
            self.subgoal_codes = sg_i, sg_f = (
                np.concatenate([sg_i, np.zeros_like(sg_i)], axis=1),
                np.concatenate([sg_f, np.zeros_like(sg_f)], axis=1),
            )
        _write(sg_i, sg_f, n, code())
        if n < self._used:  # zeroing a fresh slot would make all its pages resident
            self._w[n] = 0.0
        self._used = max(self._used, n + 1)
        self.subgoals.append(subgoal)
        self.records.append(MacroRecord(subgoal.name, created_at))
        return n

    def remove(self, index: int) -> None:
        """Drop a macro (its record goes with it; callers keep what they need first)."""
        n = len(self.subgoals)
        self._w[index : n - 1] = self._w[index + 1 : n]
        for table in self.subgoal_codes:
            table[:, index : n - 1] = table[:, index + 1 : n].copy()
        del self.subgoals[index]
        del self.records[index]

    def status(self, obs: np.ndarray, current: int = -1) -> np.ndarray:
        """Per macro, ``(may start here, subgoal reached)`` in ``obs`` (rows of a ``(2, n)``
        array), by the compiled step's test; ``current`` is the observation's cluster."""
        n = len(self.subgoals)
        out = np.zeros((2, n), dtype=np.bool_)
        obs = np.ascontiguousarray(obs, dtype=np.float64)
        _kernels.macro_status(obs, int(current), *self.subgoal_codes, n, out)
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
        return _kernels.bank_values(self._w, idx, m, np.empty((m, self.n_primitives)))

    def learn(
        self,
        idx: np.ndarray,
        action: int,
        reached_next: np.ndarray,
        values_next: np.ndarray,
        step: float,
        gamma: float,
        which: range | None = None,
        gap: float = 0.0,
    ) -> None:
        """One-step Q-learning of every macro (or those in ``which``) on ``(s, a, s')``
        (``_kernels.bank_learn``, the agents' compiled rule).

        The pseudo-reward is 1 where the subgoal is reached in ``s'``, which is then terminal.
        ``gap`` > 0 is advantage learning's β (``LearningConfig.macro_action_gap``).
        """
        span = range(len(self)) if which is None else which
        _kernels.bank_learn(
            self._w, np.ascontiguousarray(idx, dtype=np.int64), action,
            np.ascontiguousarray(reached_next, dtype=np.bool_), values_next, float(step),
            float(gamma), span.start, span.stop, _NO_POTENTIAL, False, float(gap),
        )  # fmt: skip
