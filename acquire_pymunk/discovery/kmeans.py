"""Adaptive k-means (MacQueen 1967; Moody & Darken 1989), online, in the space of sensations.

Each vector joins the nearest centre if its squared Euclidean distance is within ``threshold``,
moving that centre to the running mean of its members; otherwise it founds a new cluster. The
rule is one compiled function, ``kernels.clusters.cluster_update``, which acQuire's compiled step calls
too. The centres are indexed in a hashed grid over a few of the vector's dimensions, with cells a
little wider than the threshold's square root, so every centre within the threshold of a vector is
in its cell or a neighbouring one: the search is exact and does not slow down as clusters
accumulate. Distances are added as ``np.square(centres - x).sum(axis=1)`` adds them (NumPy's
pairwise sum per row); the nearest centre is the first of the smallest.

>>> km = AdaptiveKMeans(dim=2, threshold=5.0)
>>> km.observe(np.array([0.0, 0.0])), km.observe(np.array([1.0, 1.0])), km.observe(np.array([9.0, 0.0]))
(0, 0, 1)
>>> km.centres.tolist(), km.counts.tolist()
([[0.5, 0.5], [9.0, 0.0]], [2, 1])
"""

from __future__ import annotations

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.features import SonarRoles
from acquire_pymunk.learning.kernels import clusters as K
from acquire_pymunk.scenario import COMPASS_RANGES, SIDE_NAMES, needs_compass, needs_side_sensors

__all__ = [
    "AdaptiveKMeans",
    "clustering_variables",
    "clustering_vector_indices",
    "grid_dimensions",
]

DEFAULT_CLUSTERING = (
    "sonar_0", "sonar_30", "sonar_-30", "sonar_-135", "sonar_135", "door_distance", "door_bearing",
    "room",
)  # fmt: skip


SIDE_DISTANCES = SIDE_NAMES[::2]
"""The side sensors' distances (``SensorSpec.door_sides``), which ``sides`` clustering adds."""


def clustering_variables(names: tuple[str, ...], kind: str = "paper") -> tuple[str, ...]:
    """The clustering vector's entries (``DiscoveryConfig.clustering``): the sonars, door distance
    and bearing and the room, and for ``sides`` the side sensors' distances after them; for
    ``compass``, only entries that do not turn with the robot: the compass's ranges, the door
    distance and the room (a cluster is then a place, whatever the heading)."""
    if kind == "compass":
        if not set(COMPASS_RANGES) <= set(names):
            raise needs_compass("clustering", kind)
        return (*COMPASS_RANGES, "door_distance", "room")
    variables = tuple(n for n in names if n.startswith("sonar_")) + DEFAULT_CLUSTERING[5:]
    if kind == "sides":
        if not set(SIDE_DISTANCES) <= set(names):
            raise needs_side_sensors("clustering", kind)
        variables += SIDE_DISTANCES
    return variables


def clustering_vector_indices(
    names: tuple[str, ...], variables: tuple[str, ...] | None = None, room_weight: float = 10.0
) -> tuple[np.ndarray, np.ndarray]:
    """Positions and weights of the clustering vector's entries in the observation.

    The default vector is the 5 sonars, door distance and bearing, and ``room_weight · room`` so that
    no cluster spans two rooms (:func:`clustering_variables`).
    """
    if variables is None:
        variables = clustering_variables(names)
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
        grid_dims: the vector's dimensions the grid index uses (default: the first four); they
            set the search's speed, never its answers.
    """

    def __init__(
        self,
        dim: int,
        threshold: float = 5.0,
        capacity: int = 256,
        grid_dims: np.ndarray | None = None,
    ) -> None:
        if not threshold > 0:
            raise ConfigError("threshold", threshold, "must be positive")
        self.dim = dim
        self.threshold = float(threshold)
        self.grid_dims = np.asarray(
            range(min(K.MAX_GRID_DIMS, dim)) if grid_dims is None else grid_dims, dtype=np.int64
        )
        n_g = len(self.grid_dims)
        if not (
            1 <= n_g <= K.MAX_GRID_DIMS and np.all((self.grid_dims >= 0) & (self.grid_dims < dim))
        ):
            raise ConfigError("grid_dims", self.grid_dims.tolist(), f"must be 1 to "
                              f"{K.MAX_GRID_DIMS} of the vector's {dim} dimensions")  # fmt: skip
        self._centres = np.zeros((capacity, dim))
        self._counts = np.zeros(capacity, dtype=np.int64)
        self.n = 0
        self.version = 0
        """Counts reallocations of the arrays (compiled code that holds them notices by it)."""
        self.rebuild_index()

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

    @property
    def grid(self) -> tuple[np.ndarray, float, np.ndarray, np.ndarray, np.ndarray]:
        """``(grid_dims, inv_cell, head, links, q)``: the index, for compiled callers."""
        return self.grid_dims, self.inv_cell, self._head, self._links, self._q

    def nearest(self, x: np.ndarray) -> tuple[int, float]:
        """The nearest centre over all of them and its squared distance (``(-1, inf)`` with no
        clusters); for analysis: clustering only needs the centres within the threshold."""
        j, d2 = K.nearest_centre(self._centres, self.n, np.asarray(x, dtype=np.float64))
        return int(j), float(d2)

    def _within(self, x: np.ndarray) -> tuple[int, float]:
        dims, inv_cell, head, links, q = self.grid
        j, d2 = K.grid_nearest(self._centres, x, dims, inv_cell, head, links, q, self.threshold)
        return int(j), float(d2)

    def query(self, x: np.ndarray) -> int:
        """The cluster ``x`` falls in (nearest centre within the threshold), or -1; no update."""
        j, d2 = self._within(np.asarray(x, dtype=np.float64))
        return j if d2 <= self.threshold else -1

    def observe(self, x: np.ndarray) -> int:
        """Assign ``x`` (joining and moving the nearest centre, or founding a cluster); its id."""
        if self.n == len(self._centres):
            self.grow()
        x = np.asarray(x, dtype=np.float64)
        j, d2 = self._within(x)
        dims, inv_cell, head, links, q = self.grid
        cluster, self.n = K.cluster_update(
            self._centres, self._counts, self.n, x, j, d2, self.threshold, dims, inv_cell, head,
            links, q,
        )  # fmt: skip
        return int(cluster)

    def grow(self) -> None:
        """Double the capacity (the arrays are reallocated and the grid rebuilt)."""
        cap = 2 * len(self._centres)
        n = self.n
        self.version += 1
        centres = np.zeros((cap, self.dim))
        centres[:n] = self._centres[:n]
        counts = np.zeros(cap, dtype=np.int64)
        counts[:n] = self._counts[:n]
        self._centres, self._counts = centres, counts
        self.rebuild_index()

    def rebuild_index(self) -> None:
        """The grid index, derived from the threshold, the capacity and the centres: built anew
        (at construction, growth and load) and filled with the centres."""
        self.inv_cell = 1.0 / (np.sqrt(self.threshold) * (1.0 + 1e-6))
        """1 / the grid's cell width (a little more than the threshold's square root)."""
        self._head = np.full(K.GRID_BUCKETS, -1, dtype=np.int64)
        self._links = np.full((len(self._centres), 4), -1, dtype=np.int64)
        self._q = np.zeros((2, len(self.grid_dims)), dtype=np.int64)
        self.reindex()

    def reindex(self) -> None:
        """Rebuild the grid from the centres (after they were changed from outside)."""
        dims, inv_cell, head, links, q = self.grid
        K.grid_rebuild(self._centres, self.n, dims, inv_cell, head, links, q)


def grid_dimensions(variables: tuple[str, ...], roles: SonarRoles) -> np.ndarray:
    """Positions in the clustering vector of the grid's dimensions: the room, the door distance,
    the sonar ahead and the first rear sonar (those that exist; else the first four entries).

    The grid only indexes the cluster centres for the nearest-centre search, which is exact
    whatever the dimensions; they set its speed, not its answers."""
    rear = [n for n in roles.names if n not in roles.forward]
    wanted = ["room", "door_distance", *([roles.ahead] if roles.ahead else []), *rear[:1]]
    dims = [variables.index(v) for v in wanted if v in variables]
    return np.array(dims or range(min(4, len(variables))), dtype=np.int64)
