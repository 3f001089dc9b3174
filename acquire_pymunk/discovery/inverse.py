"""The inverse mapping from sensory space to the world: where the robot was when it was in a cluster.

For every cluster, a histogram over 1 ft × 1 ft tiles of the robot's true positions at the steps
whose observation fell in that cluster (the simulator knows; the agent never sees it). A macro's
subgoal histogram is its cluster's; its centroid and whether it is near a doorway (within 2.5 ft of
a doorway's centre, SPEC §8) follow from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from acquire_pymunk.scenario import Scenario

__all__ = ["NEAR_DOORWAY", "SubgoalMap", "SubgoalSummary", "near_doorway"]

NEAR_DOORWAY = 2.5
"""Feet from a doorway's centre within which a subgoal counts as "near the doorway"."""


def near_doorway(scenario: Scenario, x: float, y: float, radius: float = NEAR_DOORWAY) -> bool:
    """Whether ``(x, y)`` lies within ``radius`` of the centre of one of the world's doorways."""
    return any(math.hypot(x - d.center[0], y - d.center[1]) <= radius for d in scenario.doors)


@dataclass(frozen=True)
class SubgoalSummary:
    """Where a subgoal lies in the world."""

    histogram: np.ndarray
    """Visits per tile, shape ``(ny, nx)``, row ``iy`` covering ``y ∈ [y0 + iy, y0 + iy + 1)``."""
    x: float
    """Visit-weighted centroid x, feet (nan if never visited)."""
    y: float
    near_doorway: bool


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
        self.counts = np.zeros((64, self.ny, self.nx), dtype=np.int32)
        self.macro_counts: np.ndarray | None = None

    def observe(self, obs: np.ndarray, x: float, y: float, agent: object) -> None:
        """Add this step's position to the histogram of the agent's current cluster.

        An agent without clusters but with fixed macros (the doorway agent) gets one histogram per
        macro instead, filled where the macro's subgoal holds.
        """
        cluster = getattr(agent, "current_cluster", None)
        ix = min(self.nx - 1, max(0, int((x - self.origin[0]) / self.tile)))
        iy = min(self.ny - 1, max(0, int((y - self.origin[1]) / self.tile)))
        if cluster is None:
            bank = getattr(agent, "bank", None)
            if bank is None or not len(bank):
                return
            if self.macro_counts is None or len(self.macro_counts) != len(bank):
                self.macro_counts = np.zeros((len(bank), self.ny, self.nx), dtype=np.int32)
            self.macro_counts[bank.reached(obs), iy, ix] += 1
            return
        if cluster < 0:
            return
        if cluster >= len(self.counts):
            grown = np.zeros((2 * cluster + 1, self.ny, self.nx), dtype=np.int32)
            grown[: len(self.counts)] = self.counts
            self.counts = grown
        self.counts[cluster, iy, ix] += 1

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
            return SubgoalSummary(hist, math.nan, math.nan, False)
        iy, ix = np.indices(hist.shape)
        x = float(self.origin[0] + self.tile * ((ix + 0.5) * hist).sum() / total)
        y = float(self.origin[1] + self.tile * ((iy + 0.5) * hist).sum() / total)
        return SubgoalSummary(hist, x, y, near_doorway(self.scenario, x, y))
