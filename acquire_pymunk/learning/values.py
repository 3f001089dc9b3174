"""Linear action values over tile-coded features: one weight column per action.

Weights are stored ``(features, actions)`` so the values of every action in a state are the sum of
``n_active`` contiguous rows. New actions (macros) are new columns, added while learning.

>>> q = ActionValues(size=6, n_actions=2, n_active=2, initial_value=1.0)
>>> idx = np.array([0, 4])
>>> q.values(idx).tolist()
[1.0, 1.0]
>>> q.update(idx, 1, 0.25); q.values(idx).tolist()
[1.0, 1.5]
"""

from __future__ import annotations

import numpy as np

from acquire_pymunk.learning.kernels import values as kv

__all__ = ["ActionValues"]


class ActionValues:
    """``Q(s, a) = Σ_i w[φ_i(s), a]`` over the active features ``φ(s)``.

    Rows are initialised lazily: a row holds its columns' initial weights from the first time one
    of its features is active (``touched``). Most rows of the paper's oversized tilings are never
    active, and their memory is never touched (the paper's features number 1M, the codes its
    tilings can produce 185k). Every value is what an eagerly filled table would give.

    Args:
        size: number of features.
        n_actions: number of columns to start with.
        n_active: active features per state (to spread ``initial_value`` over them).
        initial_value: ``Q(s, a)`` of every state and action before learning.
        capacity: columns to reserve, so that adding actions up to it copies nothing.

    The sums and updates are the compiled rules of ``kernels.values`` (``row_sums``, ``column_sum``,
    ``add_to_column``), which the agents' compiled step uses too.
    """

    def __init__(
        self,
        size: int,
        n_actions: int,
        n_active: int,
        initial_value: float = 0.0,
        capacity: int | None = None,
    ) -> None:
        self.n_active = n_active
        self.initial_value = float(initial_value)
        capacity = max(n_actions, capacity or n_actions)
        self._w = np.zeros((size, capacity))  # zero pages stay unmapped until used
        self.touched = np.zeros(size, dtype=np.uint8)
        """Per row, whether it has been initialised."""
        self.column_init = np.zeros(capacity)
        """Per column, the weight an untouched row starts with."""
        self.column_init[:n_actions] = self.initial_value / n_active
        self._n = n_actions

    @property
    def w(self) -> np.ndarray:
        """The weights of the current actions, ``(features, actions)`` (a view; for analysis and
        tests: it initialises every row, so the whole table becomes resident)."""
        self._touch(np.flatnonzero(self.touched == 0))
        return self._w[:, : self._n]

    @property
    def n_actions(self) -> int:
        """Number of columns."""
        return self._n

    def _touch(self, idx: np.ndarray) -> None:
        kv.touch_rows(self._w, self.touched, self.column_init, _rows(idx), self._n)

    def values(self, idx: np.ndarray) -> np.ndarray:
        """Values of every action in the state with active features ``idx``."""
        idx = _rows(idx)
        self._touch(idx)
        return kv.row_sums(self._w, idx, self._n, np.empty(self._n))

    def value(self, idx: np.ndarray, action: int) -> float:
        """Value of one action."""
        idx = _rows(idx)
        self._touch(idx)
        return float(kv.column_sum(self._w, idx, action))

    def update(self, idx: np.ndarray, action: int, step: float) -> None:
        """Add ``step`` to each active weight of ``action`` (the TD error times the step size)."""
        idx = _rows(idx)
        self._touch(idx)
        kv.add_to_column(self._w, idx, action, float(step))

    def add_action(self) -> int:
        """Append a column whose values start at the initial value."""
        v = self.initial_value
        if self._n == self._w.shape[1]:
            grown = np.zeros((self._w.shape[0], 2 * self._n), dtype=self._w.dtype)
            rows = np.flatnonzero(self.touched)
            grown[rows, : self._n] = self._w[rows, : self._n]
            self._w = grown
            self.column_init = np.concatenate([self.column_init, np.zeros(self._n)])
        col = self._n
        self.column_init[col] = v / self.n_active
        self._w[np.flatnonzero(self.touched), col] = self.column_init[col]
        self._n += 1
        return col

    def remove_action(self, column: int) -> None:
        """Drop a column; the later ones move down by one."""
        rows = np.flatnonzero(self.touched)
        n = self._n
        self._w[rows, column : n - 1] = self._w[rows, column + 1 : n]
        self.column_init[column : n - 1] = self.column_init[column + 1 : n].copy()
        self._n -= 1


def _rows(idx: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(idx, dtype=np.int64)
