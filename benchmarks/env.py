"""Environment steps per second per backend: bare backend, raw ForagingEnv, and through gymnasium.make.

Random actions (uniform; forward accelerations three times as likely, so the robot roams), full
observation every step. All figures come from this one process, so the ratios compare like with like.

    python benchmarks/env.py [--scenario two_rooms] [--steps 50000]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
from backends import steps_per_second as backend_steps_per_second

import acquire_pymunk  # noqa: F401 - registers the env ids
from acquire_pymunk import ENV_ID, ForagingEnv, load_scenario
from acquire_pymunk.validate import validation_action_probabilities


def env_steps_per_second(env, actions: list[int], repeats: int) -> float:
    best = 0.0
    for _ in range(repeats):
        env.reset(seed=0)
        step = env.step
        t0 = time.perf_counter()
        for a in actions:
            step(a)
        best = max(best, len(actions) / (time.perf_counter() - t0))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="two_rooms")
    parser.add_argument("--steps", type=int, default=50_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    dyn = scenario.dynamics
    probs = validation_action_probabilities(dyn.n_actions, len(dyn.linear_accelerations))
    actions = np.random.default_rng(0).choice(dyn.n_actions, size=args.steps, p=probs).tolist()
    print(f"scenario {scenario.name}, {args.steps} steps, best of {args.repeats}")
    print(
        f"{'backend':<10} {'bare backend':>13} {'ForagingEnv':>12} {'gym.make':>10} {'env/bare':>9}"
    )
    for backend in ("analytic", "pymunk"):
        bare = backend_steps_per_second(args.scenario, backend, args.steps, args.repeats)
        raw = env_steps_per_second(ForagingEnv(scenario, backend=backend), actions, args.repeats)
        made = env_steps_per_second(
            gym.make(ENV_ID, scenario=scenario, backend=backend), actions, args.repeats
        )
        print(f"{backend:<10} {bare:>13,.0f} {raw:>12,.0f} {made:>10,.0f} {raw / bare:>9.2f}")


if __name__ == "__main__":
    main()
