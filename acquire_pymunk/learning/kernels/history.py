"""acQuire's reward history and trajectories, and the analysis map of where clusters lie: the rules
that ``discovery.peaks`` and ``discovery.inverse`` apply step by step, compiled (the run's compiled
loop applies them too).

- a peak (:func:`push_reward`): a step whose reward exceeds the threshold, is strictly above the
  reward before it and at least the reward after it, known one step late; ``history`` holds
  ``[reward before the candidate, the candidate's reward, the threshold]``;
- a trajectory (:func:`append_cluster`): cluster ids in a buffer and its length;
- a position histogram (:func:`map_tile`, :func:`map_add`): the tile of a true position.
"""

from __future__ import annotations

from acquire_pymunk._compiled import kernel

__all__ = ["append_cluster", "map_add", "map_tile", "push_reward", "would_peak"]

H_BEFORE, H_CANDIDATE, H_THRESHOLD = range(3)


@kernel
def would_peak(history, reward):
    """Whether pushing ``reward`` would report the previous step as a peak."""
    c = history[H_CANDIDATE]
    return c > history[H_THRESHOLD] and c > history[H_BEFORE] and c >= reward


@kernel
def push_reward(history, reward):
    """Add the next reward; whether the *previous* step was a peak."""
    peak = would_peak(history, reward)
    history[H_BEFORE] = history[H_CANDIDATE]
    history[H_CANDIDATE] = reward
    return peak


@kernel
def append_cluster(buffer, length, cluster):
    """Record a step's cluster in a trajectory of ``length[0]`` (the caller keeps room)."""
    buffer[length[0]] = cluster
    length[0] += 1


@kernel
def map_tile(grid, x, y):
    """``(row, column)`` of the tile holding ``(x, y)`` in ``grid = [x0, y0, tile, nx, ny]``,
    clipped to the grid."""
    nx, ny = int(grid[3]), int(grid[4])
    ix = min(nx - 1, max(0, int((x - grid[0]) / grid[2])))
    iy = min(ny - 1, max(0, int((y - grid[1]) / grid[2])))
    return iy, ix


@kernel
def map_add(counts, row, grid, x, y):
    """Count a visit of ``(x, y)`` in histogram ``row`` of ``counts``."""
    iy, ix = map_tile(grid, x, y)
    counts[row, iy, ix] += 1
