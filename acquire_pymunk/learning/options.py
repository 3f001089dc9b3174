"""Macro-actions as options: a subgoal over the observation and the macro's own action values.

A macro is available where its subgoal does not hold (and inside its initiation set, for the
hand-coded doorway macros); it runs its own greedy policy over primitives, gets a pseudo-reward of +1
on reaching the subgoal, and ends there or after ``timeout`` steps (SPEC §6). All macros share one
smaller tile coding; their weights are stacked ``(macros, features, primitives)`` so that every
macro learns off-policy from every primitive transition in one vectorised update.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from acquire_pymunk.learning import _kernels

__all__ = ["DoorwaySubgoal", "MacroBank", "MacroRecord", "Subgoal"]


@runtime_checkable
class Subgoal(Protocol):
    """A region of sensory space a macro tries to reach."""

    name: str

    def reached(self, obs: np.ndarray) -> bool:
        """Whether the observation lies in the subgoal region."""
        ...

    def available(self, obs: np.ndarray) -> bool:
        """Whether the macro may start here (at least: the subgoal does not hold)."""
        ...


@dataclass(frozen=True)
class DoorwaySubgoal:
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

    def reached(self, obs: np.ndarray) -> bool:
        """In the room and within ``radius`` of its nearest doorway's centre."""
        return obs[self.room_index] == self.room and obs[self.door_distance_index] <= self.radius

    def available(self, obs: np.ndarray) -> bool:
        """In the room, outside the doorway region."""
        return obs[self.room_index] == self.room and obs[self.door_distance_index] > self.radius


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

    @property
    def w(self) -> np.ndarray:
        """The current macros' weights, ``(macros, features, primitives)`` (a view)."""
        return self._w[: len(self.subgoals)]

    def __len__(self) -> int:
        return len(self.subgoals)

    def add(self, subgoal: Subgoal, created_at: int = 0) -> int:
        """Add a macro with all-zero values; return its index."""
        n = len(self.subgoals)
        if n == len(self._w):
            grown = np.zeros((max(1, 2 * n), self.size, self.n_primitives))
            grown[:n] = self._w[:n]
            self._w = grown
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
        del self.subgoals[index]
        del self.records[index]

    def reached(self, obs: np.ndarray) -> np.ndarray:
        """Per macro, whether its subgoal holds."""
        return np.fromiter((g.reached(obs) for g in self.subgoals), bool, len(self.subgoals))

    def available(self, obs: np.ndarray) -> np.ndarray:
        """Per macro, whether it may start here."""
        return np.fromiter((g.available(obs) for g in self.subgoals), bool, len(self.subgoals))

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
    ) -> None:
        """One-step Q-learning of every macro (or those in ``which``) on ``(s, a, s')``
        (``_kernels.bank_learn``, the agents' compiled rule).

        The pseudo-reward is 1 where the subgoal is reached in ``s'``, which is then terminal.
        """
        span = range(len(self)) if which is None else which
        _kernels.bank_learn(
            self._w, np.ascontiguousarray(idx, dtype=np.int64), action,
            np.ascontiguousarray(reached_next, dtype=np.bool_), values_next, float(step),
            float(gamma), span.start, span.stop,
        )  # fmt: skip
