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

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments import load_results
from acquire_pymunk.experiments.folder import open_folder
from acquire_pymunk.experiments.tables import markdown, paired_rows


def table(
    results, pairs: list[tuple[str, str]], points: list[int], seed: int, pool: bool = False
) -> list[str]:
    """Markdown lines: one row per (pair, point) (``experiments.tables``, the package's rule)."""
    try:
        return markdown(paired_rows(results, pairs, points, seed, pool))
    except ConfigError as err:
        raise SystemExit(str(err)) from None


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
