"""Evidence for acQuire-macros: macros created per filter, how many near the doorway, and reward.

    python benchmarks/discovery_evidence.py [--seeds 5] [--steps 300000] [--workers 2]

Runs the acQuire agent with the ``paper`` and ``auto`` filters and the primitive and doorway-macro
baselines on ``two_rooms`` (Pymunk backend), one process per run, and prints one table. All in
the paper's configuration (``PAPER_LEARNING``, ``PAPER_DISCOVERY``): the README's table of what the
paper's acQuire does here; ``macro_levers.py`` measures the improved defaults.
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import acquire_pymunk as ap
from acquire_pymunk.discovery import (
    PAPER_DISCOVERY,
    AcquireMacrosAgent,
    DiscoveryConfig,
    SubgoalMap,
)
from acquire_pymunk.learning import PAPER_LEARNING


def one_run(kind: str, seed: int, steps: int) -> dict:
    env = ap.ForagingEnv("two_rooms", backend="pymunk")
    s, names = env.scenario, env.observation_names
    smap = SubgoalMap(s)
    paper = ap.LearningConfig(**PAPER_LEARNING)
    if kind.startswith("acquire"):
        discovery = DiscoveryConfig(**PAPER_DISCOVERY, filter=kind.split("-")[1])
        agent = AcquireMacrosAgent(s, names, 13, paper, discovery)
    elif kind == "primitive":
        agent = ap.PrimitiveQAgent(s, names, 13, paper)
    else:
        agent = ap.DoorwayMacroAgent(s, names, 13, paper)
    t0 = time.perf_counter()
    rec = ap.run_agent(
        env, agent, steps, seed=seed, observers=[smap] if kind.startswith("acq") else []
    )
    macros = []
    for m in rec.macros + rec.dropped:
        entry = {
            "name": m.name,
            "created_at": m.created_at,
            "executions": m.executions,
            "successes": m.successes,
            "dropped": "dropped_at" in m.extra,
        }
        if "cluster" in m.extra:
            summ = smap.summary(m.extra["cluster"])
            entry.update(x=summ.x, y=summ.y, near_doorway=summ.near_doorway)
        macros.append(entry)
    return {
        "kind": kind,
        "seed": seed,
        "seconds": time.perf_counter() - t0,
        "per10k": rec.reward_per(10_000).tolist(),
        "macros": macros,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=300_000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default="discovery_evidence.json")
    parser.add_argument(
        "--agents", nargs="+", default=["acquire-paper", "acquire-auto", "primitive", "doorway"]
    )
    args = parser.parse_args()
    kinds = args.agents
    jobs = [(k, s) for k in kinds for s in range(args.seeds)]
    with ProcessPoolExecutor(args.workers) as pool:
        futures = [pool.submit(one_run, k, s, args.steps) for k, s in jobs]
        results = [f.result() for f in futures]
    with open(args.out, "w") as f:
        json.dump(results, f)
    print(f"two_rooms, pymunk, {args.seeds} seeds x {args.steps} steps")
    print(
        f"{'agent':<14} {'macros/run':>10} {'near door':>10} {'kept':>5} {'reward/10k first 10%':>21}"
        f" {'last 10%':>9} {'total':>7}"
    )
    for k in kinds:
        rs = [r for r in results if r["kind"] == k]
        n = len(rs[0]["per10k"])
        tenth = max(1, n // 10)
        created = [len(r["macros"]) for r in rs]
        near = [sum(m.get("near_doorway", False) for m in r["macros"]) for r in rs]
        kept = [sum(not m["dropped"] for m in r["macros"]) for r in rs]
        first = np.mean([np.mean(r["per10k"][:tenth]) for r in rs])
        last = np.mean([np.mean(r["per10k"][-tenth:]) for r in rs])
        total = np.mean([sum(r["per10k"]) for r in rs])
        print(
            f"{k:<14} {np.mean(created):>10.1f} {np.mean(near):>10.1f} {np.mean(kept):>5.1f}"
            f" {first:>21.1f} {last:>9.1f} {total:>7.0f}"
        )


if __name__ == "__main__":
    main()
