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

from acquire_pymunk.learning.kernels.history import append_cluster, push_reward, would_peak

__all__ = ["PeakDetector", "TrajectoryBuffer"]


class PeakDetector:
    """Online detection of local maxima of the reward history above a threshold.

    Args:
        threshold: a peak's reward must exceed this (default: any positive reward).
    """

    def __init__(self, threshold: float = 0.0) -> None:
        self.threshold = float(threshold)
        self.history = np.array([-np.inf, -np.inf, self.threshold])
        """``[reward before the candidate, the previous step's reward, the threshold]``
        (``kernels.history``: the compiled loop pushes rewards into it too)."""

    def would_peak(self, reward: float) -> bool:
        """What :meth:`push` will return for ``reward``, without pushing it."""
        return bool(would_peak(self.history, float(reward)))

    def push(self, reward: float) -> bool:
        """Add the next reward; return whether the *previous* step was a peak."""
        return bool(push_reward(self.history, float(reward)))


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
        self.buffer = np.zeros(1024, dtype=np.int64)
        """The current trajectory in its first :attr:`current_length` entries (it doubles as it
        fills; the compiled loop appends to it while it has room)."""
        self.length = np.zeros(1, dtype=np.int64)

    def append(self, cluster: int) -> None:
        """Record the cluster of the newest step."""
        self.make_room()
        append_cluster(self.buffer, self.length, cluster)

    def make_room(self) -> None:
        """Make sure one more step fits."""
        if self.length[0] == len(self.buffer):
            self.buffer = np.concatenate([self.buffer, np.zeros_like(self.buffer)])

    def close(self) -> None:
        """End the trajectory at a peak; the next step starts a new one."""
        self.finished.append(self.buffer[: self.length[0]].copy())
        self.length[0] = 0

    @property
    def current_length(self) -> int:
        """Steps recorded since the last peak."""
        return int(self.length[0])
