"""Steps per second of each simulator backend on each bundled scenario.

Each step is one action (drawn as in the validation rollouts, so the robot roams and collides)
followed by the five sonar ray casts, the work an environment step needs from its backend.
Both backends run in this one process, one after the other, so their ratio is a fair comparison.

    python benchmarks/backends.py [--steps 50000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from acquire_pymunk import bundled_scenarios, load_scenario, make_simulator
from acquire_pymunk.validate import validation_action_probabilities


def steps_per_second(scenario_name: str, backend: str, steps: int, repeats: int) -> float:
    scenario = load_scenario(scenario_name)
    sim = make_simulator(scenario, backend)
    dyn = scenario.dynamics
    probs = validation_action_probabilities(dyn.n_actions, len(dyn.linear_accelerations))
    actions = np.random.default_rng(0).choice(dyn.n_actions, size=steps, p=probs).tolist()
    bearings = np.array(scenario.sensors.sonar_bearings)
    out = np.empty(len(bearings))
    best = 0.0
    for _ in range(repeats):
        sim.reset(sim.state._replace(x=scenario.robot.start[0], y=scenario.robot.start[1]))
        t0 = time.perf_counter()
        for a in actions:
            sim.step(a)
            sim.cast_rays(bearings + sim.state.theta, 30.0, out)
        best = max(best, steps / (time.perf_counter() - t0))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=50_000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(
        f"{'scenario':<14} {'analytic steps/s':>17} {'pymunk steps/s':>15} {'pymunk/analytic':>16}"
    )
    for name in bundled_scenarios():
        a = steps_per_second(name, "analytic", args.steps, args.repeats)
        p = steps_per_second(name, "pymunk", args.steps, args.repeats)
        print(f"{name:<14} {a:>17,.0f} {p:>15,.0f} {p / a:>16.2f}", flush=True)


if __name__ == "__main__":
    main()
