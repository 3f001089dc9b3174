"""What 20 live macros cost a step, lever by lever.

    python benchmarks/macro_cost.py [--steps N] [--rounds R]

One core, Pymunk backend, two_rooms. Each variant's agent learns 20,000 steps, is given macros for
its most visited clusters until it has 20 (as ``run_all.py``'s 20-macro row), then is timed for
``N`` steps; the variants take turns for ``R`` rounds and the median is printed (µs per step).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

import acquire_pymunk as ap
from acquire_pymunk.discovery import PAPER_DISCOVERY, AcquireMacrosAgent, DiscoveryConfig
from acquire_pymunk.discovery.subgoals import propose_new_subgoal_macro
from acquire_pymunk.learning import PAPER_LEARNING, LearningConfig

DEFAULT = LearningConfig()
VARIANTS = {
    "default": (DEFAULT, DiscoveryConfig()),
    "default, no replay": (replace(DEFAULT, macro_replay=0), DiscoveryConfig()),
    "default, no replay, smdp, split": (
        replace(DEFAULT, macro_replay=0, macro_values="smdp", macro_features="split"),
        DiscoveryConfig(),
    ),
    "the paper's levers": (LearningConfig(**PAPER_LEARNING), DiscoveryConfig(**PAPER_DISCOVERY)),
}


def us_per_step(learning: LearningConfig, discovery: DiscoveryConfig, steps: int) -> float:
    """µs per step of an agent with 20 macros alive."""
    env = ap.ForagingEnv("two_rooms", backend="pymunk")
    agent = AcquireMacrosAgent(env.scenario, env.observation_names, 13, learning,
                               replace(discovery, max_macros=20))  # fmt: skip
    ap.run_agent(env, agent, 20_000, seed=1)
    km, taken = agent.kmeans, set(agent.subgoal_clusters.tolist())
    for c in np.argsort(-km.counts, kind="stable"):
        if agent.n_macros == 20:
            break
        if int(c) not in taken:
            agent.create_new_macro(propose_new_subgoal_macro(int(c), km.centres, km.counts, [],
                                                             agent.t))  # fmt: skip
    t0 = time.perf_counter()
    ap.run_agent(env, agent, steps, seed=0)
    return (time.perf_counter() - t0) / steps * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    us_per_step(*VARIANTS["default"], 2_000)  # compile or load the kernels
    times: dict[str, list[float]] = {k: [] for k in VARIANTS}
    for _ in range(args.rounds):
        for name, (learning, discovery) in VARIANTS.items():
            times[name].append(us_per_step(learning, discovery, args.steps))
    print("| 20 macros alive | µs per step (median) |\n|---|---|")
    for name, ts in times.items():
        print(f"| {name} | {float(np.median(ts)):.2f} |")


if __name__ == "__main__":
    main()
