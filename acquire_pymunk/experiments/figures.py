"""The paper's Figure 2 from experiment results. Each function takes data and returns a ``Figure``.

Left: the share of acQuire runs (0-1) in which each 1 ft tile was part of some macro's subgoal. A
tile is part of a macro's subgoal when it holds at least 10 % of the visits of the macro's busiest
tile (:func:`~acquire_pymunk.discovery.inverse.subgoal_tiles`), so a stray visit does not paint
the map. Dashed circles mark the 2.5 ft "near a doorway" zones.

Right: the paper's split of the acQuire runs: runs with a macro whose subgoal covers a tile chosen
at least ``threshold`` times over all runs (15 of 30 in the paper, scaled with the run count)
against the other acQuire runs, beside the baselines; mean cumulative reward with its 95 %
confidence band (Student t over runs), and beside it the learning speed (reward per 10,000
steps). The scripted forager is a dashed reference line that does not set the scale.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from scipy import stats

from acquire_pymunk.discovery.inverse import NEAR_DOORWAY, SUBGOAL_TILE_FRACTION, subgoal_tiles
from acquire_pymunk.experiments.registry import AgentKind, AgentRole
from acquire_pymunk.experiments.results import RunResult
from acquire_pymunk.render import draw_world
from acquire_pymunk.scenario import Scenario

__all__ = [
    "SubgoalPartition",
    "fig2_left",
    "fig2_right",
    "partition_runs",
    "reward_rate",
    "subgoal_run_share",
    "subgoal_tile_counts",
]

# distinct line styles keep means that coincide visible (run k of every agent shares a seed)
_LINE_STYLES = ("-", (0, (5, 2)), "-.", (0, (1, 1.5)), (0, (8, 2, 1, 2)), (0, (3, 1, 1, 1, 1, 1)))
_OTHER_RUNS_COLOUR = "#f77f00"
"""The colour of the runs without frequent-tile subgoals, for the first discovering agent (the
others get a lighter shade of their own colour)."""
LEGEND_WIDTH = 95
"""Characters per line of a legend label (two columns across the 13-inch figure)."""
_REFERENCE_STYLE = (0, (6, 3))


def _subgoal_masks(
    results: list[RunResult], tile_fraction: float
) -> tuple[tuple[int, ...], list[list[np.ndarray]]] | None:
    """The tile grid's shape and, per run, each macro's subgoal tiles (None without macros)."""
    shapes = [r.macro_histograms.shape[1:] for r in results if len(r.macro_histograms)]
    if not shapes:
        return None
    return shapes[0], [
        [subgoal_tiles(h, tile_fraction) for h in r.macro_histograms] for r in results
    ]


def subgoal_tile_counts(
    results: list[RunResult], tile_fraction: float = SUBGOAL_TILE_FRACTION
) -> np.ndarray:
    """Per tile: how many macros (over all the given runs) had it in their subgoal."""
    masks = _subgoal_masks(results, tile_fraction)
    if masks is None:
        return np.zeros((0, 0), dtype=np.int64)
    shape, per_run = masks
    return sum((m.astype(np.int64) for run in per_run for m in run), np.zeros(shape, np.int64))


def subgoal_run_share(
    results: list[RunResult], tile_fraction: float = SUBGOAL_TILE_FRACTION
) -> np.ndarray:
    """Per tile: the share of runs (0-1) with some macro whose subgoal includes it."""
    masks = _subgoal_masks(results, tile_fraction)
    if masks is None:
        return np.zeros((0, 0), dtype=np.float64)
    shape, per_run = masks
    hits = [np.logical_or.reduce(run, axis=0) if run else np.zeros(shape, bool) for run in per_run]
    return np.mean(hits, axis=0)


@dataclass(frozen=True)
class SubgoalPartition:
    """The paper's split of the acQuire runs by where their subgoals lie."""

    threshold: int
    """A tile is "frequent" when it was part of a subgoal at least this many times."""
    frequent: list[RunResult]
    """Runs with a macro whose subgoal covers a frequent tile."""
    other: list[RunResult]
    frequent_near_doorway: float
    """Fraction of the frequent tiles' macros whose subgoal is near a doorway."""


def partition_runs(
    results: list[RunResult],
    scenario: Scenario,
    tile_fraction: float = SUBGOAL_TILE_FRACTION,
    paper_threshold: float = 15 / 30,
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
            if (subgoal_tiles(h, tile_fraction) & frequent_tiles).any()
        ]
        (frequent if hits else other).append(r)
        doorways = r.macro_doorways(scenario) if hits else []
        near += [bool(doorways[i]) for i in hits]
    return SubgoalPartition(threshold, frequent, other, float(np.mean(near)) if near else math.nan)


def fig2_left(
    scenario: Scenario,
    results: list[RunResult],
    tile_fraction: float = SUBGOAL_TILE_FRACTION,
    agent: str = "acQuire-macros",
) -> Figure:
    """The world map with, per 1 ft tile, the share of runs whose macros had it in a subgoal
    (``agent`` names the learner in the title)."""
    from matplotlib.patches import Circle

    x0, y0, x1, y1 = scenario.bounds
    aspect = (y1 - y0) / (x1 - x0)
    fig = Figure(figsize=(8.0, max(3.6, 8.0 * aspect * 0.85 + 1.2)), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    share = subgoal_run_share(results, tile_fraction)
    if share.size:
        image = ax.imshow(
            share,
            origin="lower",
            extent=(x0, x0 + share.shape[1], y0, y0 + share.shape[0]),
            cmap="viridis",
            vmin=0.0,
            vmax=1.0,
            interpolation="nearest",
            zorder=1,
        )
        fig.colorbar(image, ax=ax, shrink=0.85, label="share of runs with a subgoal on the tile")
    for door in scenario.doors:
        ax.add_patch(
            Circle(
                door.center, NEAR_DOORWAY, fill=False, ec="#ff4fa3", lw=1.2, ls=(0, (3, 2)),
                zorder=3,
            )
        )  # fmt: skip
    draw_world(
        ax, scenario, labels=True, food=False, wall_colour="white", door_colour="#ff4fa3",
        label_colour="white", outline="black", zorder=4,
    )  # fmt: skip
    n_macros = sum(len(r.macro_names) for r in results)
    ax.set_title(
        f"Where {agent} put its subgoals: {scenario.name}, {len(results)} runs, {n_macros} macros",
        fontsize=11,
    )
    ax.set_aspect("equal")
    ax.set_xlim(x0 - 0.3, x1 + 0.3)
    ax.set_ylim(y0 - 0.3, y1 + 0.3)
    ax.set_xlabel("x (ft)")
    ax.set_ylabel("y (ft)")
    fig.text(
        0.01, 0.005,
        f"A tile is in a macro's subgoal when it holds ≥ {tile_fraction:.0%} of the visits of the "
        f"macro's busiest tile. Pink: doorways, with their {NEAR_DOORWAY} ft 'near a doorway' zones.",
        fontsize=7.5, ha="left", va="bottom", color="#333333",
    )  # fmt: skip
    return fig


RATE_WINDOW = 10_000
"""Steps of the trailing window of the learning-speed panel."""


def reward_rate(result: RunResult, window: int = RATE_WINDOW) -> tuple[np.ndarray, np.ndarray]:
    """Steps and reward per ``window`` steps over the trailing window, once a window has passed.

    The window is rounded to whole curve points (at least one, at most the whole run).
    """
    k = min(len(result.curve), max(1, round(window / result.curve_stride)))
    curve = np.concatenate(([0], result.curve))
    steps = np.arange(len(curve)) * result.curve_stride
    rate = (curve[k:] - curve[:-k]) * window / (k * result.curve_stride)
    return steps[k:], rate


def _lighter(colour: str, amount: float = 0.45) -> tuple[float, float, float]:
    """``colour`` mixed with white."""
    from matplotlib.colors import to_rgb

    r, g, b = to_rgb(colour)
    return (r + (1 - r) * amount, g + (1 - g) * amount, b + (1 - b) * amount)


def _mean_band(series: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean over runs (axis 0) and the half-width of its 95 % Student-t interval."""
    mean = series.mean(axis=0)
    n = len(series)
    if n < 2:
        return mean, np.zeros_like(mean)
    half = stats.t.ppf(0.975, n - 1) * series.std(axis=0, ddof=1) / math.sqrt(n)
    return mean, half


def _groups(
    partitions: dict[str, SubgoalPartition],
    by_agent: dict[str, list[RunResult]],
    kinds: Mapping[str, AgentKind],
) -> list[tuple[str, float, str, list[RunResult]]]:
    """(colour, line width, legend label, runs) of every learner group to draw, in order."""
    groups = []
    for agent, runs in by_agent.items():
        spec = kinds[agent]
        if spec.role is AgentRole.REFERENCE:
            continue
        partition = partitions.get(agent)
        if partition is None:
            groups.append((spec.colour, 1.6, f"{spec.description} (n={len(runs)})", runs))
            continue
        t, both = partition.threshold, bool(partition.frequent and partition.other)
        if partition.frequent:
            label = (
                f"{spec.description}, runs with a subgoal on a tile chosen ≥ {t}×"
                if both
                else f"{spec.description} (every run has a subgoal on a tile chosen ≥ {t}×)"
            )
            groups.append((spec.colour, 2.6, f"{label} (n={len(partition.frequent)})",
                           partition.frequent))  # fmt: skip
        if partition.other:
            label = (
                f"{spec.description}, the other runs"
                if both
                else f"{spec.description} (no run has a subgoal on a tile chosen ≥ {t}×)"
            )
            other = _OTHER_RUNS_COLOUR if agent == next(iter(partitions)) else _lighter(spec.colour)
            groups.append((other, 1.6, f"{label} (n={len(partition.other)})",
                           partition.other))  # fmt: skip
    return groups


def _wrapped(label: str) -> str:
    """A legend label in lines that fit one of the legend's two columns (a long agent
    description would run off the figure)."""
    return textwrap.fill(label, LEGEND_WIDTH)


def _reference_label(description: str, final: float) -> str:
    """A reference line's legend label, with the food it ends at."""
    return f"{description}, reference: {final:,.0f} at the end"


def _panels(runs: list[RunResult]) -> list[tuple[object, np.ndarray, np.ndarray]]:
    """Per panel (cumulative, rate): its axis slot, the steps and the runs' series."""
    steps = np.arange(1, len(runs[0].curve) + 1) * runs[0].curve_stride
    rates = [reward_rate(r) for r in runs]
    cumulative = np.array([r.curve for r in runs], dtype=float)
    return [(0, steps, cumulative), (1, rates[0][0], np.array([r for _, r in rates]))]


def fig2_right(
    partitions: dict[str, SubgoalPartition],
    by_agent: dict[str, list[RunResult]],
    *,
    kinds: Mapping[str, AgentKind],
    log_scale: bool = False,
    scenario_name: str = "",
) -> Figure:
    """Cumulative reward and reward per 10k steps by group, means with 95 % CI bands.

    Args:
        partitions: the paper's split of each discovering agent's runs (by agent name).
        by_agent: every agent's runs; reference agents (the scripted forager) become dashed
            reference lines.
        kinds: every agent's kind (its role, description and colour), by name.
    """
    groups = [
        (c, lw, _wrapped(label), runs)
        for c, lw, label, runs in _groups(partitions, by_agent, kinds)
    ]
    references = [a for a in by_agent if kinds[a].role is AgentRole.REFERENCE]
    labels = [label for _, _, label, _ in groups] + [
        _wrapped(_reference_label(kinds[a].description, 99_999)) for a in references
    ]  # a reference's final value is not known yet: the widest it prints as
    lines = sum(label.count("\n") + 1 for label in labels)
    legend_rows = math.ceil(lines / 2)
    fig = Figure(figsize=(13.0, 4.9 + 0.2 * legend_rows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 2)
    ax_cum, ax_rate = axes
    top = {ax_cum: 0.0, ax_rate: 0.0}
    for i, (colour, lw, label, runs) in enumerate(groups):
        ls = _LINE_STYLES[i % len(_LINE_STYLES)]
        for slot, steps, series in _panels(runs):
            ax = axes[slot]
            mean, half = _mean_band(series)
            ax.plot(steps, mean, color=colour, lw=lw, ls=ls, label=label)
            ax.fill_between(steps, mean - half, mean + half, color=colour, alpha=0.18, lw=0)
            top[ax] = max(top[ax], float((mean + half).max(initial=0.0)))
    for ax in (ax_cum, ax_rate):
        ax.set_ylim(0.0 if not log_scale else None, top[ax] * 1.08 if top[ax] > 0 else None)
    off_scale: dict[Any, list[str]] = {ax_cum: [], ax_rate: []}
    for agent, runs in by_agent.items():
        spec = kinds[agent]
        if spec.role is not AgentRole.REFERENCE:
            continue
        for slot, steps, series in _panels(runs):
            ax = axes[slot]
            values = series.mean(axis=0)
            label = _wrapped(_reference_label(spec.description, values[-1]))
            ax.plot(
                steps, values, color=spec.colour, lw=1.2, ls=_REFERENCE_STYLE, scaley=False,
                label=label,
            )  # fmt: skip
            if top[ax] > 0 and values[-1] > ax.get_ylim()[1]:
                off_scale[ax].append(f"{spec.description} ends at {values[-1]:,.0f}, off the scale")
    if log_scale:
        ax_cum.set_yscale("log")
    ax_cum.set_ylabel("cumulative reward (food eaten)" + (", log scale" if log_scale else ""))
    ax_rate.set_ylabel(f"reward per {RATE_WINDOW:,} steps (trailing window)")
    for ax in (ax_cum, ax_rate):
        ax.set_xlabel("step")
        ax.grid(alpha=0.3)
    for ax, title in ((ax_cum, "Cumulative reward"), (ax_rate, "Learning speed")):
        notes = off_scale[ax]
        ax.set_title(title + (f"\n({'; '.join(notes)})" if notes else ""), fontsize=10.5)
    handles, labels = ax_cum.get_legend_handles_labels()
    # below the panels, so that no legend hides a curve however many groups there are
    fig.legend(handles, labels, loc="outside lower center", ncols=2, fontsize=8.5, frameon=False)
    world = f" on {scenario_name}" if scenario_name else ""
    split = "; acQuire-macros runs split by where their subgoals lie" if partitions else ""
    fig.suptitle(
        f"Food eaten{world}{split} (means over runs; shaded: 95 % confidence intervals of the mean)",
        fontsize=11,
    )
    return fig
