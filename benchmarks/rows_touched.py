"""How widely a learner explores: rows of its tile coding touched, and a new row's start value.

    python benchmarks/rows_touched.py FOLDER --agent NAME [--runs 3] [--at 50000 600000]

Runs again the first ``--runs`` runs of an agent of an experiment folder (its config, world and
seeds), stopping at each step count of ``--at`` to read how many rows of the main value table
the learner has touched (a row is touched when one of its features is first active) and the
value a row touched next would start at; each run's food at the last point is checked against
the folder's curve, so it is the same run. A learner that stays where it has been touches few
rows; a constant initial value keeps that number up, whatever its level.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from acquire_pymunk import ForagingEnv
from acquire_pymunk.experiments import load_results
from acquire_pymunk.experiments.config import config_from_toml
from acquire_pymunk.experiments.runner import run_seed
from acquire_pymunk.learning.run import run_agent


def measure(folder: str, agent: str, k: int, points: list[int]) -> list[tuple[int, float, float]]:
    """Per point: rows touched, a new row's start value, food so far."""
    cfg = config_from_toml(Path(folder) / "config.toml")
    env = ForagingEnv(cfg.scenario, backend=cfg.backend)
    learner = cfg.agent(agent).build(env)
    q = learner.q
    rows, food, done = [], 0.0, 0
    for n in points:
        food += run_agent(
            env, learner, n - done, run_seed(cfg.seed, k), resume=done > 0
        ).total_reward
        done = n
        rows.append((int(q.touched.sum()), float(q.column_init[0] * q.n_active), food))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder")
    ap.add_argument("--agent", required=True)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--at", type=int, nargs="+", default=[50_000, 600_000])
    args = ap.parse_args()
    points = sorted(args.at)
    curves = {r.run: r for r in load_results(args.folder) if r.agent == args.agent}
    print("| run | steps | rows touched | new-row value | food |")
    print("|---|---|---|---|---|")
    for k in range(args.runs):
        rows = measure(args.folder, args.agent, k, points)
        stored = curves[k].curve[points[-1] // curves[k].curve_stride - 1]
        if stored != rows[-1][2]:
            raise SystemExit(f"run {k}: {rows[-1][2]:g} food, the folder has {stored:g}")
        for n, (touched, value, food) in zip(points, rows, strict=True):
            print(f"| {k} | {n:,} | {touched:,} | {value:.3f} | {food:,.0f} |")


if __name__ == "__main__":
    main()
