"""check-for-peak on the reward history, and the trajectories (cluster-id sequences) between peaks.

A peak is a step whose reward exceeds ``threshold``, is strictly above the reward before it and at
least the reward after it (so a plateau counts once, at its start). Knowing the reward after it
takes one more step: :meth:`PeakDetector.push` reports a peak one step late.

>>> d = PeakDetector(threshold=0.0)
>>> [d.push(r) for r in [0, 0, 1, 0, 0, 1, 1, 0]]
[False, False, False, True, False, False, True, False]
"""

from __future__ import annotations

from collections import deque

import numpy as np

__all__ = ["PeakDetector", "TrajectoryBuffer"]


class PeakDetector:
    """Online detection of local maxima of the reward history above a threshold.

    Args:
        threshold: a peak's reward must exceed this (default: any positive reward).
    """

    def __init__(self, threshold: float = 0.0) -> None:
        self.threshold = float(threshold)
        self._before = -np.inf  # reward before the candidate
        self._candidate = -np.inf  # reward of the previous step

    def would_peak(self, reward: float) -> bool:
        """What :meth:`push` will return for ``reward``, without pushing it."""
        return (
            self._candidate > self.threshold
            and self._candidate > self._before
            and self._candidate >= reward
        )

    def push(self, reward: float) -> bool:
        """Add the next reward; return whether the *previous* step was a peak."""
        peak = self.would_peak(reward)
        self._before, self._candidate = self._candidate, float(reward)
        return peak


class TrajectoryBuffer:
    """The cluster ids of the steps since the last peak, and the last ``k`` finished trajectories.

    Memory holds at most ``k`` trajectories plus the one being recorded: a million-step run keeps
    only what find-common-subsequences needs.

    Args:
        k: number of finished trajectories kept.
    """

    def __init__(self, k: int = 10) -> None:
        self.k = k
        self.finished: deque[np.ndarray] = deque(maxlen=k)
        self._current: list[int] = []

    def append(self, cluster: int) -> None:
        """Record the cluster of the newest step."""
        self._current.append(cluster)

    def close(self) -> None:
        """End the trajectory at a peak; the next step starts a new one."""
        self.finished.append(np.array(self._current, dtype=np.int64))
        self._current = []

    @property
    def current_length(self) -> int:
        """Steps recorded since the last peak."""
        return len(self._current)
