"""Agent steps per second (agent + environment) and peak memory of a run, per agent kind.

    python benchmarks/agent.py [--steps 20000] [--backend pymunk]

Each configuration runs in a fresh process, so its peak resident memory (``ru_maxrss``) is its own.
A 1,000-step warm-up (which loads or compiles the kernels) precedes the timed run. The named rows
are registered agent kinds (the graph peers choose subgoals at 10k steps and at each doubling
after: give them ``--steps 1000000`` for a whole run's cost); the "n macros" rows are Macro
Q-learning (the default configuration) with n doorway-style subgoals of different radii: the cost
of the macros' off-policy updates and their replay grows with n.
"""

from __future__ import annotations

import argparse
import resource
import time
from concurrent.futures import ProcessPoolExecutor

import acquire_pymunk as ap
from acquire_pymunk.experiments.runner import make_agent
from acquire_pymunk.learning import DoorwaySubgoal


def measure(kind: str, n_macros: int, steps: int, backend: str) -> tuple[str, float, float]:
    env = ap.ForagingEnv("two_rooms", backend=backend)
    s, names = env.scenario, env.observation_names
    if kind != "macros":  # a registered kind, or an agent file
        agent = make_agent(kind, env)
    else:
        subgoals = [
            DoorwaySubgoal(
                k % s.n_rooms, 0.5 + 0.1 * k, names.index("room"), names.index("door_distance"),
                name=f"m{k}",
            )
            for k in range(n_macros)
        ]  # fmt: skip
        agent = ap.MacroQAgent(s, names, 13, subgoals=subgoals)
    label = kind if kind != "macros" else f"{n_macros} macros"
    ap.run_agent(env, agent, 1_000, seed=1)  # warm-up: loads (or compiles) the kernels
    t0 = time.perf_counter()
    ap.run_agent(env, agent, steps, seed=0)
    sps = steps / (time.perf_counter() - t0)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return label, sps, peak_mb


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--backend", default="pymunk")
    args = parser.parse_args()
    configs = [
        ("scripted", 0), ("primitive", 0), ("doorway", 0), ("doorway-paper", 0),
        ("acquire", 0), ("acquire-paper", 0), ("eigenoptions", 0), ("betweenness", 0),
        ("louvain", 0), ("macros", 0), ("macros", 5), ("macros", 20),
    ]  # fmt: skip
    print(f"two_rooms, {args.backend} backend, {args.steps} steps each, one process per row")
    print(f"{'agent':<20} {'steps/s':>9} {'peak MB':>8}")
    for kind, n in configs:
        with ProcessPoolExecutor(1) as pool:  # a fresh process: its own peak memory
            label, sps, peak = pool.submit(measure, kind, n, args.steps, args.backend).result()
        print(f"{label:<20} {sps:>9,.0f} {peak:>8.0f}", flush=True)


if __name__ == "__main__":
    main()
