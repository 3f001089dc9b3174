"""How a learner moves between rooms: room changes per 10k steps, and how many per food.

    python benchmarks/room_visits.py FOLDER --agent NAME [NAME ...] [--runs 3] [--workers 2]

Runs again the first ``--runs`` runs of each agent of an experiment folder (its config, world
and seeds; each run's food is checked against the folder's, so it is the same run), keeping the
robot's position at every step, and reports per agent the mean over those runs of: room changes
per 10k steps (over the whole run and over its first 30 %), food per run, room changes per food,
the share of steps chosen inside a macro and the share of room changes made inside one. A
learner that explores inside rooms changes rooms seldom; a macro into a room raises the rate;
"changes per food" says how directly each change leads to the food (with food at a random other
room's centre, a learner that always went the shortest way would need one to two).
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from acquire_pymunk import ForagingEnv
from acquire_pymunk._rooms import room_at
from acquire_pymunk.experiments import load_results
from acquire_pymunk.experiments.config import config_from_toml
from acquire_pymunk.experiments.runner import run_seed
from acquire_pymunk.learning.run import run_agent


def rooms_of(boxes: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """The room of each position, by the world's own rule (``room_at``: a point on a shared
    boundary stays where it was); a position in no room (a doorway's gap) keeps the room before."""
    room = np.empty(len(xy), dtype=np.int64)
    last = -1
    for t, (x, y) in enumerate(xy):
        here = room_at(boxes, float(x), float(y), last)
        last = here if here >= 0 else last
        room[t] = last
    return np.maximum(room, 0)


def measure(folder: str, agent: str, k: int) -> tuple[float, ...]:
    """One run's figures: changes per 10k (all, first 30 %), food, in-macro shares."""
    cfg = config_from_toml(Path(folder) / "config.toml")
    env = ForagingEnv(cfg.scenario, backend=cfg.backend)
    rec = run_agent(
        env, cfg.agent(agent).build(env), cfg.steps, run_seed(cfg.seed, k), record_positions=True
    )
    room = rooms_of(np.asarray(env.scenario.room_boxes), rec.positions)
    change = np.flatnonzero(room[1:] != room[:-1]) + 1
    early = int(cfg.steps * 0.3)
    in_macro = rec.running_macro >= 0
    return (
        len(change) / cfg.steps * 1e4,
        (change < early).sum() / early * 1e4,
        rec.total_reward,
        len(change) / max(rec.total_reward, 1.0),
        in_macro.mean(),
        in_macro[change].mean() if len(change) else 0.0,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder")
    ap.add_argument("--agent", nargs="+", required=True)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    stored = {(r.agent, r.run): r.total_reward for r in load_results(args.folder)}
    jobs = [(a, k) for a in args.agent for k in range(args.runs)]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(measure, [args.folder] * len(jobs), *zip(*jobs, strict=True)))
    print("| agent | room changes / 10k | first 30 % | food | changes per food | steps in "
          "macros | changes in macros |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for (a, k), r in zip(jobs, rows, strict=True):
        if stored.get((a, k), r[2]) != r[2]:
            raise SystemExit(f"run {k} of {a}: {r[2]:g} food, the folder has {stored[(a, k)]:g}")
    for a in args.agent:
        m = np.mean([r for (b, _), r in zip(jobs, rows, strict=True) if b == a], axis=0)
        print(
            f"| {a} | {m[0]:.1f} | {m[1]:.1f} | {m[2]:,.0f} | {m[3]:.1f} | {m[4]:.0%} | {m[5]:.0%} |"
        )


if __name__ == "__main__":
    main()
