"""Adaptive k-means (MacQueen 1967; Moody & Darken 1989), online, in the space of sensations.

Each vector joins the nearest centre if its squared Euclidean distance is within ``threshold``,
moving that centre to the running mean of its members; otherwise it founds a new cluster. Centres
live in one preallocated array that doubles when full, so the nearest-centre search is one
vectorised pass however many clusters there are. The distances are computed exactly as
``np.square(centres - x).sum(axis=1)`` (NumPy's pairwise sum per row), an order the compiled
agent step reproduces bit for bit; the nearest centre is the first of the smallest.

>>> km = AdaptiveKMeans(dim=2, threshold=5.0)
>>> km.observe(np.array([0.0, 0.0])), km.observe(np.array([1.0, 1.0])), km.observe(np.array([9.0, 0.0]))
(0, 0, 1)
>>> km.centres.tolist(), km.counts.tolist()
([[0.5, 0.5], [9.0, 0.0]], [2, 1])
"""

from __future__ import annotations

import numpy as np

from acquire_pymunk.errors import ConfigError

__all__ = ["AdaptiveKMeans", "clustering_vector_indices"]

DEFAULT_CLUSTERING = (
    "sonar_0", "sonar_30", "sonar_-30", "sonar_-135", "sonar_135", "door_distance", "door_bearing",
    "room",
)  # fmt: skip


def clustering_vector_indices(
    names: tuple[str, ...], variables: tuple[str, ...] | None = None, room_weight: float = 10.0
) -> tuple[np.ndarray, np.ndarray]:
    """Positions and weights of the clustering vector's entries in the observation.

    The default vector is the 5 sonars, door distance and bearing, and ``room_weight · room`` so that
    no cluster spans two rooms (SPEC §7).
    """
    if variables is None:
        variables = tuple(n for n in names if n.startswith("sonar_")) + DEFAULT_CLUSTERING[5:]
    missing = [v for v in variables if v not in names]
    if missing:
        raise ConfigError("clustering", missing, f"not observation entries {names}")
    idx = np.array([names.index(v) for v in variables], dtype=np.intp)
    weights = np.array([room_weight if v == "room" else 1.0 for v in variables])
    return idx, weights


class AdaptiveKMeans:
    """Online clustering with a distance threshold (squared Euclidean).

    Args:
        dim: length of the vectors.
        threshold: a vector joins a cluster if its squared distance to the centre is at most this.
        capacity: initial room for centres (grows by doubling).
    """

    def __init__(self, dim: int, threshold: float = 5.0, capacity: int = 256) -> None:
        if not threshold > 0:
            raise ConfigError("threshold", threshold, "must be positive")
        self.dim = dim
        self.threshold = float(threshold)
        self._centres = np.zeros((capacity, dim))
        self._counts = np.zeros(capacity, dtype=np.int64)
        self.n = 0
        self.version = 0
        """Counts the changes made here (compiled code that also changes the centres and keeps
        an index of them notices the others by it)."""
        self._scores = np.zeros(capacity)
        self._diff = np.zeros((capacity, dim))

    @property
    def centres(self) -> np.ndarray:
        """The current centres, shape ``(n, dim)`` (a view)."""
        return self._centres[: self.n]

    @property
    def counts(self) -> np.ndarray:
        """Members per cluster, i.e. visits (a view)."""
        return self._counts[: self.n]

    @property
    def capacity(self) -> int:
        """Centres that fit before the arrays grow."""
        return len(self._centres)

    def nearest(self, x: np.ndarray) -> tuple[int, float]:
        """Index of the nearest centre and its squared distance (``(-1, inf)`` with no clusters)."""
        n = self.n
        if n == 0:
            return -1, float("inf")
        d2 = np.square(self._centres[:n] - x, out=self._diff[:n]).sum(axis=1, out=self._scores[:n])
        j = int(d2.argmin())
        return j, float(d2[j])

    def query(self, x: np.ndarray) -> int:
        """The cluster ``x`` falls in (nearest centre within the threshold), or -1; no update."""
        j, d2 = self.nearest(x)
        return j if d2 <= self.threshold else -1

    def observe(self, x: np.ndarray, nearest: tuple[int, float] | None = None) -> int:
        """Assign ``x`` (joining and moving the nearest centre, or founding a cluster); its id.

        Args:
            x: the vector.
            nearest: ``self.nearest(x)``, if the caller already has it.
        """
        j, d2 = self.nearest(x) if nearest is None else nearest
        self.version += 1
        if d2 <= self.threshold:
            self._counts[j] += 1
            c = self._centres[j]
            c += (x - c) / self._counts[j]
            return j
        if self.n == len(self._centres):
            self.grow()
        j = self.n
        self._centres[j] = x
        self._counts[j] = 1
        self.n += 1
        return j

    def grow(self) -> None:
        """Double the capacity (the arrays are reallocated)."""
        cap = 2 * len(self._centres)
        n = self.n
        self.version += 1
        centres = np.zeros((cap, self.dim))
        centres[:n] = self._centres[:n]
        counts = np.zeros(cap, dtype=np.int64)
        counts[:n] = self._counts[:n]
        self._centres, self._counts = centres, counts
        self._scores = np.zeros(cap)
        self._diff = np.zeros((cap, self.dim))
