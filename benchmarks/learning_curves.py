"""Reward per 10,000 steps of the learning agents over one long run each (the learning evidence).

    python benchmarks/learning_curves.py [--steps 500000] [--agents primitive doorway]
        [--backends analytic pymunk] [--workers 2] [--set alpha=0.05 ...]

Each (agent, backend) pair is one run with seed 0, in its own process; the table gives reward per
10k steps at a few points of the run, and the full curves are written as JSON (``--out``).
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor

import acquire_pymunk as ap

AGENTS = {
    "primitive": ap.PrimitiveQAgent,
    "doorway": ap.DoorwayMacroAgent,
}


def one_run(agent: str, backend: str, steps: int, overrides: dict) -> dict:
    env = ap.ForagingEnv("two_rooms", backend=backend)
    config = ap.LearningConfig(**overrides)
    if agent == "scripted":
        learner = ap.ScriptedForager(env.observation_names)
    else:
        learner = AGENTS[agent](env.scenario, env.observation_names, 13, config)
    t0 = time.perf_counter()
    rec = ap.run_agent(env, learner, steps, seed=0)
    wall = time.perf_counter() - t0
    return {
        "agent": agent,
        "backend": backend,
        "steps": steps,
        "seconds": wall,
        "per10k": rec.reward_per(10_000).tolist(),
        "macros": [(m.name, m.executions, m.successes) for m in rec.macros],
    }


def parse_set(items: list[str]) -> dict:
    out = {}
    for item in items:
        key, _, value = item.partition("=")
        out[key] = type(getattr(ap.LearningConfig(), key))(value)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=500_000)
    parser.add_argument("--agents", nargs="+", default=["primitive", "doorway"])
    parser.add_argument("--backends", nargs="+", default=["analytic", "pymunk"])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE")
    parser.add_argument("--out", default="learning_curves.json")
    args = parser.parse_args()
    overrides = parse_set(args.set)
    jobs = [(a, b) for a in args.agents for b in args.backends]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(
            pool.map(
                one_run, *zip(*jobs, strict=True), [args.steps] * len(jobs), [overrides] * len(jobs)
            )
        )
    marks = [0, 4, 9, 19, 29, 39, 49]
    print(f"reward per 10k steps on two_rooms, seed 0, config {ap.LearningConfig(**overrides)}")
    header = " ".join(f"{(m + 1) * 10:>5}k" for m in marks)
    print(f"{'agent':<10} {'backend':<9} {header}  {'total':>6} {'steps/s':>8}")
    for r in results:
        cells = " ".join(
            f"{r['per10k'][m]:>6}" if m < len(r["per10k"]) else "     -" for m in marks
        )
        sps = r["steps"] / r["seconds"]
        print(f"{r['agent']:<10} {r['backend']:<9} {cells}  {sum(r['per10k']):>6} {sps:>8,.0f}")
    with open(args.out, "w") as f:
        json.dump(results, f)


if __name__ == "__main__":
    main()
