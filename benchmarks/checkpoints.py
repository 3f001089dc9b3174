"""Paired comparisons of experiment folders at several points of their runs.

    python benchmarks/checkpoints.py FOLDER [FOLDER ...] --pairs B:A [B:A ...]
        [--at 100000 300000 500000 1000000] [--seed 0] [--pool]

The first n steps of a run are the n-step run of its seed, so one folder of 1M-step runs answers
"who is ahead at 300k" too: each run's cumulative reward is read off its curve at n. For every
pair ``B:A`` (agent names; several folders are merged, so ``B`` may come from another folder run
on the same root seed; an agent in two folders must have the same runs there, and is then read
once) the table gives, per point, both means, their ratio, the paired difference
``B − A`` with its 95 % bootstrap CI (run k of A against run k of B: the same seed), and how many
seeds B wins. The bootstrap streams are spawned from ``--seed`` in the order of the pairs and
points, so the same command always prints the same table (another list of pairs may give CIs
that differ in the last digit).

A folder given as ``FOLDER@SUFFIX`` has ``SUFFIX`` appended to its agents' names, so that two
folders of the same agents run on one root seed with another setting (``run --set``) pair run
for run: ``results/g99 results/g999@-g999 --pairs primitive-g999:primitive``.

With ``--pool`` the folders' root seeds are independent experiments: each pair is formed
within a root seed (its folders merged as above, so ``B`` may come from another folder of that
seed), and the paired differences of all root seeds are pooled into one CI.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np

from acquire_pymunk.experiments import load_results
from acquire_pymunk.experiments.folder import open_folder
from acquire_pymunk.experiments.stats import compare


def reward_at(run, steps: int) -> float:
    """A run's cumulative reward after ``steps`` steps (a point of its curve)."""
    i = steps // run.curve_stride - 1
    if steps % run.curve_stride or not 0 <= i < len(run.curve):
        raise ValueError(f"{steps:,} steps is not a point of {run.name}'s curve")
    return float(run.curve[i])


def table(
    results, pairs: list[tuple[str, str]], points: list[int], seed: int, pool: bool = False
) -> list[str]:
    """Markdown lines: one row per (pair, point). ``results``: ``(root seed, run)`` pairs; a
    run is known by its run index, or with ``pool`` by its root seed and run index."""
    by: dict[str, dict[object, object]] = {}
    for f, r in results:
        key = (f, r.run) if pool else r.run
        seen = by.setdefault(r.agent, {}).get(key)
        # the same run in two folders run on one root seed must be the same run: that is what
        # makes pairing across folders sound, so it is checked, not assumed
        if seen is not None and not (seen.seed == r.seed and seen.same_outcome(r)):
            raise SystemExit(f"run {r.run} of {r.agent} differs between the folders")
        by[r.agent][key] = r
    seeds = np.random.SeedSequence(seed, spawn_key=(0x4350,))
    lines = [
        "| B | A | steps | mean B | mean A | ratio | B − A, paired (95 % CI) | B wins (ties) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for b, a in pairs:
        missing = [n for n in (a, b) if n not in by]
        if missing:
            raise SystemExit(f"no runs of {missing} in the folders (have {sorted(by)})")
        runs = sorted(set(by[a]) & set(by[b]))
        if any(by[a][k].seed != by[b][k].seed for k in runs):
            raise SystemExit(f"{a} and {b} were not run on the same seeds")
        for n in points:
            xa = np.array([reward_at(by[a][k], n) for k in runs])
            xb = np.array([reward_at(by[b][k], n) for k in runs])
            c = compare(xa, xb, seeds.spawn(1)[0], paired=True)
            ratio = xb.mean() / xa.mean() if xa.mean() else float("nan")
            lines.append(
                f"| {b} | {a} | {n:,} | {xb.mean():,.0f} | {xa.mean():,.0f} | {ratio:.2f} | "
                f"{c.difference:+,.0f} [{c.ci[0]:+,.0f}, {c.ci[1]:+,.0f}] | "
                f"{int((xb > xa).sum())}/{len(runs)} ({int((xb == xa).sum())}) |"
            )
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="+", type=Path, help="FOLDER, or FOLDER@SUFFIX")
    ap.add_argument("--pairs", nargs="+", required=True, help="B:A, agent names")
    ap.add_argument("--at", nargs="+", type=int, default=[100_000, 300_000, 500_000, 1_000_000])
    ap.add_argument("--seed", type=int, default=0, help="root seed of the bootstrap")
    ap.add_argument("--pool", action="store_true", help="pool independent folders' pairs")
    args = ap.parse_args(argv)
    pairs = []
    for p in args.pairs:
        b, sep, a = p.partition(":")
        if not sep or not a or not b:
            ap.error(f"--pairs {p!r}: expected B:A")
        pairs.append((b, a))
    results = []
    for arg in args.folders:
        folder, _, suffix = str(arg).partition("@")
        seed = open_folder(folder).config.seed
        results += [(seed, replace(r, agent=r.agent + suffix)) for r in load_results(folder)]
    print("\n".join(table(results, pairs, args.at, args.seed, args.pool)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
