"""Paired tables of experiment folders at checkpoints of their runs: what a results page shows.

The first ``n`` steps of a run are the ``n``-step run of its seed, so one folder of 1M-step runs
answers "who is ahead at 300k" too: each run's food is read off its curve at ``n``
(``RunResult.food_at``). For every pair ``(B, A)`` of agents (folders run on the same root seed
are merged, so ``B`` may come from another folder; an agent in two folders must have the same
runs there, which is checked, not assumed) a row per checkpoint gives both means, their ratio,
the paired difference ``B − A`` with its 95 % bootstrap CI (run k of A against run k of B: the
same seed) and how many seeds B wins. With ``pool``, each pair is formed within a root seed and
the paired differences of all root seeds are pooled into one CI. The bootstrap streams are
spawned from ``seed`` in the order of the pairs and points, so a table is reproducible.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments.results import RunResult
from acquire_pymunk.experiments.stats import compare

__all__ = ["PairRow", "markdown", "paired_rows"]

HEADER = (
    "| B | A | steps | mean B | mean A | ratio | B − A, paired (95 % CI) | B wins (ties) |",
    "|---|---|---|---|---|---|---|---|",
)
COLUMNS = ("b", "a", "steps", "mean_b", "mean_a", "ratio", "difference", "ci_low", "ci_high",
           "wins", "ties", "runs", "start")  # fmt: skip


@dataclass(frozen=True)
class PairRow:
    """One pair at one checkpoint."""

    b: str
    a: str
    steps: int
    mean_b: float
    mean_a: float
    ratio: float
    difference: float
    ci_low: float
    ci_high: float
    wins: int
    ties: int
    runs: int
    start: int = 0
    """The food of steps ``start`` to ``steps`` (a window, such as the first 50k steps after
    the food moved); 0: from the run's start."""

    def line(self) -> str:
        """The row as Markdown."""
        steps = f"{self.start:,}–{self.steps:,}" if self.start else f"{self.steps:,}"
        return (
            f"| {self.b} | {self.a} | {steps} | {self.mean_b:,.0f} | {self.mean_a:,.0f} "
            f"| {self.ratio:.2f} | {self.difference:+,.0f} [{self.ci_low:+,.0f}, "
            f"{self.ci_high:+,.0f}] | {self.wins}/{self.runs} ({self.ties}) |"
        )


def _by_agent(results: Iterable[tuple[int, RunResult]], pool: bool) -> dict[str, dict]:
    by: dict[str, dict[object, RunResult]] = {}
    for root, r in results:
        key = (root, r.run) if pool else r.run
        seen = by.setdefault(r.agent, {}).get(key)
        if seen is not None and not (seen.seed == r.seed and seen.same_outcome(r)):
            raise ConfigError("tables", r.name, "differs between the folders it is in")
        by[r.agent][key] = r
    return by


def paired_rows(
    results: Iterable[tuple[int, RunResult]],
    pairs: list[tuple[str, str]],
    points: list[int],
    seed: int = 0,
    pool: bool = False,
    windows: list[tuple[int, int]] = (),
) -> list[PairRow]:
    """The table's rows. ``results``: ``(root seed, run)``; a run is known by its run index, or
    with ``pool`` by its root seed and run index. Each pair has a row per point (the food up
    to it), then one per window ``(start, end)`` (the food of those steps).

    Raises:
        ConfigError: for an agent without runs, pairs not run on the same seeds, or a point
            that is not on the runs' curves.
    """
    by = _by_agent(results, pool)
    seeds = np.random.SeedSequence(seed, spawn_key=(0x4350,))
    rows = []
    for b, a in pairs:
        missing = [n for n in (a, b) if n not in by]
        if missing:
            raise ConfigError("tables", missing, f"no runs of these (have {sorted(by)})")
        runs = sorted(set(by[a]) & set(by[b]))
        if not runs or any(by[a][k].seed != by[b][k].seed for k in runs):
            raise ConfigError("tables", (b, a), "were not run on the same seeds")
        for start, n in [(0, p) for p in points] + [tuple(w) for w in windows]:
            try:
                xa = np.array([by[a][k].food_between(start, n) for k in runs])
                xb = np.array([by[b][k].food_between(start, n) for k in runs])
            except ValueError as err:
                raise ConfigError("tables", [start, n] if start else n, str(err)) from None
            c = compare(xa, xb, seeds.spawn(1)[0], paired=True)
            ratio = float(xb.mean() / xa.mean()) if xa.mean() else float("nan")
            rows.append(PairRow(b, a, n, float(xb.mean()), float(xa.mean()), ratio,
                                c.difference, *c.ci, int((xb > xa).sum()),
                                int((xb == xa).sum()), len(runs), start))  # fmt: skip
    return rows


def markdown(rows: list[PairRow]) -> list[str]:
    """The rows as a Markdown table."""
    return [*HEADER, *(r.line() for r in rows)]
