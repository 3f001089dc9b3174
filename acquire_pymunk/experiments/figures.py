"""The paper's Figure 2 from experiment results. Each function takes data and returns a ``Figure``.

Left: over the acQuire runs, how often each 1 ft tile of the world was part of a macro's subgoal. A
tile is part of a macro's subgoal when it holds at least ``tile_fraction`` of the macro's busiest
tile's visits (so a stray visit does not paint the map).

Right: mean cumulative reward, with a band of ± one standard error, of the acQuire runs with a macro
ending in a tile chosen at least ``threshold`` times (15 of 30 runs in the paper, scaled with the run
count) against the other acQuire runs, beside the baselines and the scripted ceiling.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from acquire_pymunk.experiments.results import RunResult
from acquire_pymunk.render import draw_world
from acquire_pymunk.scenario import Scenario

__all__ = ["SubgoalPartition", "fig2_left", "fig2_right", "partition_runs", "subgoal_tile_counts"]

COLOURS = {
    "acquire: frequent subgoals": "#d62828",
    "acquire: other": "#f77f00",
    "primitive": "#264653",
    "doorway": "#2a9d8f",
    "scripted": "#6c757d",
}


def macro_tiles(histogram: np.ndarray, tile_fraction: float = 0.1) -> np.ndarray:
    """Boolean mask of the tiles that are part of a macro's subgoal."""
    top = histogram.max(initial=0)
    if top == 0:
        return np.zeros(histogram.shape, dtype=bool)
    return histogram >= tile_fraction * top


def subgoal_tile_counts(results: list[RunResult], tile_fraction: float = 0.1) -> np.ndarray:
    """Per tile: how many macros (over all the given runs) had it in their subgoal."""
    shapes = [r.macro_histograms.shape[1:] for r in results if len(r.macro_histograms)]
    if not shapes:
        return np.zeros((0, 0), dtype=np.int64)
    counts = np.zeros(shapes[0], dtype=np.int64)
    for r in results:
        for h in r.macro_histograms:
            counts += macro_tiles(h, tile_fraction)
    return counts


@dataclass(frozen=True)
class SubgoalPartition:
    """The paper's split of the acQuire runs by where their subgoals lie."""

    threshold: int
    """A tile is "frequent" when it was part of a subgoal at least this many times."""
    frequent: list[RunResult]
    """Runs with a macro whose subgoal covers a frequent tile."""
    other: list[RunResult]
    frequent_near_doorway: float
    """Fraction of the frequent tiles' macros whose centroid is near a doorway."""


def partition_runs(
    results: list[RunResult], tile_fraction: float = 0.1, paper_threshold: float = 15 / 30
) -> SubgoalPartition:
    """Split runs by whether one of their macros ends in a frequently chosen tile."""
    counts = subgoal_tile_counts(results, tile_fraction)
    threshold = max(1, math.ceil(paper_threshold * len(results)))
    frequent_tiles = counts >= threshold if counts.size else np.zeros((0, 0), bool)
    frequent, other, near = [], [], []
    for r in results:
        hits = [
            i
            for i, h in enumerate(r.macro_histograms)
            if (macro_tiles(h, tile_fraction) & frequent_tiles).any()
        ]
        (frequent if hits else other).append(r)
        near += [bool(r.macro_near_doorway[i]) for i in hits]
    return SubgoalPartition(threshold, frequent, other, float(np.mean(near)) if near else math.nan)


def fig2_left(scenario: Scenario, results: list[RunResult], tile_fraction: float = 0.1) -> Figure:
    """The world map with the count per 1 ft tile of how often it was part of a macro's subgoal."""
    x0, y0, x1, y1 = scenario.bounds
    fig = Figure(figsize=(8.0, max(3.0, 8.0 * (y1 - y0) / (x1 - x0) * 0.9)), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    counts = subgoal_tile_counts(results, tile_fraction)
    if counts.size:
        image = ax.imshow(
            counts,
            origin="lower",
            extent=(x0, x0 + counts.shape[1], y0, y0 + counts.shape[0]),
            cmap="gray",
            interpolation="nearest",
        )
        fig.colorbar(image, ax=ax, shrink=0.8, label="times part of a macro's subgoal")
    # walls in blue, doorways in green: both stand out on the grey counts, as in the paper
    draw_world(ax, scenario, labels=True, food=False, wall_colour="#1f77b4", door_colour="#2ca02c")
    n_macros = sum(len(r.macro_names) for r in results)
    ax.set_title(
        f"Subgoal locations of acQuire's macros: {n_macros} macros over {len(results)} runs"
    )
    ax.set_aspect("equal")
    ax.set_xlim(x0 - 0.3, x1 + 0.3)
    ax.set_ylim(y0 - 0.3, y1 + 0.3)
    ax.set_xlabel("x (ft)")
    ax.set_ylabel("y (ft)")
    return fig


def _band(ax, results: list[RunResult], label: str, colour: str, lw: float) -> None:
    if not results:
        return
    curves = np.array([r.curve for r in results], dtype=float)
    steps = np.arange(1, curves.shape[1] + 1) * results[0].curve_stride
    mean = curves.mean(axis=0)
    sem = curves.std(axis=0, ddof=1) / math.sqrt(len(curves)) if len(curves) > 1 else 0 * mean
    ax.plot(steps, mean, color=colour, lw=lw, label=f"{label} (n={len(results)})")
    ax.fill_between(steps, mean - sem, mean + sem, color=colour, alpha=0.2, lw=0)


def fig2_right(partition: SubgoalPartition, baselines: dict[str, list[RunResult]]) -> Figure:
    """Mean cumulative reward (± one standard error) per group of runs."""
    fig = Figure(figsize=(8.0, 5.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    _band(
        ax,
        partition.frequent,
        "acquire: frequent subgoals",
        COLOURS["acquire: frequent subgoals"],
        2.8,
    )
    _band(ax, partition.other, "acquire: other", COLOURS["acquire: other"], 1.4)
    for name in ("primitive", "doorway", "scripted"):
        _band(ax, baselines.get(name, []), name, COLOURS[name], 1.4)
    ax.set_xlabel("step")
    # symlog: the scripted ceiling is ten to a hundred times the learners; linear below 10 food
    ax.set_yscale("symlog", linthresh=10.0)
    ax.set_ylabel("cumulative reward (food eaten, symlog scale)")
    ax.set_title(
        f"acQuire runs with a macro ending in a tile chosen ≥ {partition.threshold} times vs the rest"
    )
    ax.legend(loc="upper left", fontsize=9)
    ax.grid(alpha=0.3)
    return fig
