"""The inverse mapping from sensory space to the world: where the robot was when it was in a cluster.

For every cluster, a histogram over 1 ft × 1 ft tiles of the robot's true positions at the steps
whose observation fell in that cluster (the simulator knows; the agent never sees it). A macro's
subgoal histogram is its cluster's; its centroid and the doorways it is near follow from it.

**The subgoal's tiles** are those holding at least 10 % of its busiest tile's visits (so a stray visit
does not count); Figure 2 left paints these. **Near a doorway** (within 2.5 ft of its centre): the
subgoal's tiles fall into connected regions (8-neighbour), and a doorway is near the subgoal when the
visit-weighted centroid of one of those regions lies within 2.5 ft of the doorway's centre. A
subgoal in one place is tested by its centroid, as the paper does; a subgoal with two places (the
hand-coded "a doorway of this room" in a room with two doors) is near both doors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from acquire_pymunk.learning.kernels.history import map_add, map_tile
from acquire_pymunk.learning.kernels.loop import MAP_CLUSTERS, MAP_MACROS, MAP_NONE
from acquire_pymunk.scenario import Scenario

__all__ = [
    "NEAR_DOORWAY",
    "SUBGOAL_TILE_FRACTION",
    "SubgoalMap",
    "SubgoalSummary",
    "near_doorway",
    "subgoal_doorways",
    "subgoal_tiles",
]

NEAR_DOORWAY = 2.5
"""Feet from a doorway's centre within which a subgoal counts as "near the doorway"."""

SUBGOAL_TILE_FRACTION = 0.1
"""A tile is part of a subgoal when it holds at least this share of the subgoal's busiest tile."""

_EIGHT_NEIGHBOURS = np.ones((3, 3), dtype=bool)


def near_doorway(scenario: Scenario, x: float, y: float, radius: float = NEAR_DOORWAY) -> bool:
    """Whether ``(x, y)`` lies within ``radius`` of the centre of one of the world's doorways."""
    return any(math.hypot(x - d.center[0], y - d.center[1]) <= radius for d in scenario.doors)


def subgoal_tiles(
    histogram: np.ndarray, tile_fraction: float = SUBGOAL_TILE_FRACTION
) -> np.ndarray:
    """Boolean mask of the tiles that are part of a subgoal (all false if it was never visited)."""
    top = histogram.max(initial=0)
    if top == 0:
        return np.zeros(histogram.shape, dtype=bool)
    return histogram >= tile_fraction * top


def subgoal_doorways(
    scenario: Scenario,
    histogram: np.ndarray,
    tile: float = 1.0,
    radius: float = NEAR_DOORWAY,
    tile_fraction: float = SUBGOAL_TILE_FRACTION,
) -> tuple[int, ...]:
    """Indices of the doorways (``scenario.doors``) near a subgoal, given its tile histogram.

    The histogram's grid starts at the scenario's lower-left bound, ``tile`` feet per cell.
    """
    from scipy import ndimage  # here, not at import: SciPy costs every agent process ~20 MB

    labels, regions = ndimage.label(subgoal_tiles(histogram, tile_fraction), _EIGHT_NEIGHBOURS)
    if regions == 0:
        return ()
    x0, y0 = scenario.bounds[:2]
    weights = np.where(labels > 0, histogram, 0).astype(np.float64)
    index = np.arange(1, regions + 1)
    mass = ndimage.sum_labels(weights, labels, index)
    iy, ix = np.indices(histogram.shape)
    cx = x0 + tile * ndimage.sum_labels(weights * (ix + 0.5), labels, index) / mass
    cy = y0 + tile * ndimage.sum_labels(weights * (iy + 0.5), labels, index) / mass
    return tuple(
        d
        for d, door in enumerate(scenario.doors)
        if np.any(np.hypot(cx - door.center[0], cy - door.center[1]) <= radius)
    )


@dataclass(frozen=True)
class SubgoalSummary:
    """Where a subgoal lies in the world."""

    histogram: np.ndarray
    """Visits per tile, shape ``(ny, nx)``, row ``iy`` covering ``y ∈ [y0 + iy, y0 + iy + 1)``."""
    x: float
    """Visit-weighted centroid x, feet (nan if never visited)."""
    y: float
    doorways: tuple[int, ...]
    """Indices of the doorways near the subgoal (see the module docstring)."""

    @property
    def near_doorway(self) -> bool:
        """Whether the subgoal is near some doorway."""
        return bool(self.doorways)


class SubgoalMap:
    """Per-cluster histograms of true positions, filled step by step by :func:`run_agent`.

    Args:
        scenario: the world (its bounds set the grid).
        tile: tile side, feet.
    """

    def __init__(self, scenario: Scenario, tile: float = 1.0) -> None:
        self.scenario = scenario
        x0, y0, x1, y1 = scenario.bounds
        self.origin = (x0, y0)
        self.tile = tile
        self.nx = max(1, math.ceil((x1 - x0) / tile))
        self.ny = max(1, math.ceil((y1 - y0) / tile))
        self.grid = np.array([x0, y0, tile, self.nx, self.ny], dtype=np.float64)
        """``[x0, y0, tile, nx, ny]``, as ``kernels.history.map_tile`` reads it."""
        self.counts = np.zeros((64, self.ny, self.nx), dtype=np.int32)
        self.macro_counts: np.ndarray | None = None

    def observe(self, obs: np.ndarray, x: float, y: float, agent: object) -> None:
        """Add this step's position to the histogram of the agent's current cluster.

        An agent without clusters but with fixed macros (the doorway agent) gets one histogram per
        macro instead, filled where the macro's subgoal holds.
        """
        cluster = getattr(agent, "current_cluster", None)
        if cluster is None:
            counts = self.macro_rows(agent)
            if counts is None:
                return
            # the agent's compiled step has just tested every subgoal in obs
            reached = getattr(agent, "macros_reached", None)
            iy, ix = map_tile(self.grid, x, y)
            counts[agent.bank.reached(obs) if reached is None else reached, iy, ix] += 1
            return
        if cluster < 0:
            return
        self.make_room(cluster)
        map_add(self.counts, cluster, self.grid, x, y)

    def make_room(self, cluster: int) -> None:
        """Make sure cluster ``cluster`` has a histogram (the table doubles as it fills)."""
        if cluster >= len(self.counts):
            grown = np.zeros((2 * cluster + 1, self.ny, self.nx), dtype=np.int32)
            grown[: len(self.counts)] = self.counts
            self.counts = grown

    def macro_rows(self, agent: object) -> np.ndarray | None:
        """The per-macro histograms of an agent with fixed macros (made on first use), or
        ``None`` for an agent without macros."""
        bank = getattr(agent, "bank", None)
        if bank is None or not len(bank):
            return None
        if self.macro_counts is None or len(self.macro_counts) != len(bank):
            self.macro_counts = np.zeros((len(bank), self.ny, self.nx), dtype=np.int32)
        return self.macro_counts

    def loop_counts(self, agent: object) -> tuple[int, np.ndarray]:
        """What the run's compiled loop counts for ``agent``, as :meth:`observe` would: the
        kind (``kernels.loop.MAP_*``) and the histograms it adds to."""
        if getattr(agent, "current_cluster", None) is not None:
            return MAP_CLUSTERS, self.counts
        counts = self.macro_rows(agent)
        if counts is None:
            return MAP_NONE, self.counts
        return MAP_MACROS, counts

    def summary(self, cluster: int) -> SubgoalSummary:
        """Histogram, centroid and doorway test of one cluster."""
        if cluster < len(self.counts):
            return self._summarise(self.counts[cluster].copy())
        return self._summarise(np.zeros((self.ny, self.nx), dtype=np.int32))

    def macro_summary(self, index: int) -> SubgoalSummary:
        """Histogram, centroid and doorway test of a fixed macro (agents without clusters)."""
        if self.macro_counts is None or index >= len(self.macro_counts):
            return self._summarise(np.zeros((self.ny, self.nx), dtype=np.int32))
        return self._summarise(self.macro_counts[index].copy())

    def _summarise(self, hist: np.ndarray) -> SubgoalSummary:
        total = hist.sum()
        if total == 0:
            return SubgoalSummary(hist, math.nan, math.nan, ())
        iy, ix = np.indices(hist.shape)
        x = float(self.origin[0] + self.tile * ((ix + 0.5) * hist).sum() / total)
        y = float(self.origin[1] + self.tile * ((iy + 0.5) * hist).sum() / total)
        return SubgoalSummary(hist, x, y, subgoal_doorways(self.scenario, hist, self.tile))
