"""Macro-actions as options: a subgoal over the observation (``learning.subgoals``) and the
macro's own action values.

A macro is available where its subgoal does not hold (and inside its initiation set, for the
hand-coded doorway macros); it runs its own greedy policy over primitives, gets a pseudo-reward of +1
on reaching the subgoal, and ends there or after ``timeout`` steps. All macros share one smaller
tile coding; their weights are stacked ``(macros, features, primitives)`` so that every macro
learns off-policy from every primitive transition in one compiled update, and their records
(runs, successes) live beside them, where the compiled step keeps them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.kernels import records as R
from acquire_pymunk.learning.kernels.macros import macro_status
from acquire_pymunk.learning.kernels.values import bank_values
from acquire_pymunk.learning.subgoals import Subgoal, SubgoalCode, _check_code, _tables, _write

if TYPE_CHECKING:
    pass

__all__ = ["MacroBank", "MacroRecord"]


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
        # reserved up front: growing copies every macro's table (np.zeros maps pages lazily).
        # A feature's row holds every macro's values side by side, (features, macros,
        # primitives): a step reads one row for all macros, not one row in each macro's table
        self._rows = np.zeros((size, capacity, n_primitives))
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

    @property
    def _w(self) -> np.ndarray:
        """Every slot's weights, ``(slots, features, primitives)`` (a view of the rows; the
        layout agent files hold)."""
        return self._rows.transpose(1, 0, 2)

    @_w.setter
    def _w(self, w: np.ndarray) -> None:
        self._rows = np.ascontiguousarray(np.transpose(w, (1, 0, 2)))

    @property
    def capacity(self) -> int:
        """Macros there is memory for."""
        return self._rows.shape[1]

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
        if n == self.capacity:
            grown = np.zeros((self.size, max(1, 2 * n), self.n_primitives))
            grown[:, :n] = self._rows[:, :n]
            self._rows = grown
        if n == self.stats.ints.shape[1]:
            cols = 2 * n
            self.subgoal_codes = tuple(_zeros_like_grown(t, cols) for t in self.subgoal_codes)
            self.stats = R.MacroStats(*(_zeros_like_grown(t, cols) for t in self.stats))
        _write(*self.subgoal_codes, n, c, self.tilings(c))
        self.stats.ints[:, n] = 0
        self.stats.floats[R.MS_RECENT, n] = 1.0  # the benefit of the doubt
        if n < self._used:  # a fresh slot is zero already
            self._rows[:, n] = 0.0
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
        self._rows[:, index : n - 1] = self._rows[:, index + 1 : n]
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
        out = np.empty((m, self.n_primitives))
        return bank_values(self._rows, idx, self.subgoal_codes[0], m, out)
