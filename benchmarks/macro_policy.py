"""How good are the learnt macro policies? The doorway macros' greedy policies from random starts.

    python benchmarks/macro_policy.py [--steps 300000] [--seeds 3] [--starts 200]
        [--set macro_gamma=0.95 ...] [--workers 2]

Trains the hand-coded doorway agent (``DoorwayMacroAgent``, the default configuration with the
``--set`` changes) for ``--steps`` steps, then freezes it and runs each room's macro by its own
greedy policy from ``--starts`` random poses in that room (at rest, any heading; the food in
another room), until the doorway is reached or the macro timeout passes. The scripted forager's
door-seeking runs from the same starts as a yardstick. Prints, per seed and room, the share of
starts that reached the doorway and the mean steps of those that did.
"""

from __future__ import annotations

import argparse
import ast
import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import acquire_pymunk as ap


def evaluate(steps: int, seed: int, starts: int, changes: dict) -> list[str]:
    env = ap.ForagingEnv("two_rooms", backend="analytic")
    names, rooms = env.observation_names, env.scenario.rooms
    config = ap.LearningConfig(**changes)
    agent = ap.DoorwayMacroAgent(env.scenario, names, int(env.action_space.n), config)
    record = ap.run_agent(env, agent, steps, seed)
    scripted = ap.ScriptedForager(names)
    room_i, door_i = names.index("room"), names.index("door_distance")
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(99,)))
    margin = env.scenario.robot.radius + 0.2
    lines = [f"seed {seed}: {record.total_reward:,.0f} food in {steps:,} steps"]
    for m, room in enumerate(rooms):
        other = rooms[(m + 1) % len(rooms)]
        food = [(other.min[0] + other.max[0]) / 2, (other.min[1] + other.max[1]) / 2]
        result = {"macro": [], "scripted": []}
        for _ in range(starts):
            pose = {
                "x": rng.uniform(room.min[0] + margin, room.max[0] - margin),
                "y": rng.uniform(room.min[1] + margin, room.max[1] - margin),
                "theta": rng.uniform(0.0, 2 * math.pi),
            }
            for who, taken in result.items():
                obs, _ = env.reset(seed=0, options={"state": pose, "food": food})
                for k in range(config.macro_timeout + 1):
                    if obs[room_i] == m and obs[door_i] <= config.doorway_radius:
                        taken.append(k)
                        break
                    if k == config.macro_timeout:
                        break
                    if who == "macro":
                        values = agent.bank.values(agent.macro_coder.indices(obs))[m]
                        action = int(np.argmax(values))
                    else:
                        action = scripted.step(0.0, obs)
                    obs, *_ = env.step(action)
        for who, taken in result.items():
            mean = f"{np.mean(taken):.1f}" if taken else "–"
            lines.append(
                f"  room {room.name}, {who:8s}: reached {len(taken) / starts:.0%} of starts, "
                f"mean steps {mean}"
            )
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300_000)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--starts", type=int, default=200)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--set", nargs="*", default=[], help="LearningConfig changes, name=value")
    args = parser.parse_args(argv)
    changes = {}
    for item in args.set:
        name, _, value = item.partition("=")
        try:
            changes[name] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            changes[name] = value
    ap.LearningConfig(**changes)  # a bad change fails here, with its name
    with ProcessPoolExecutor(args.workers) as pool:
        jobs = [
            pool.submit(evaluate, args.steps, s, args.starts, changes) for s in range(args.seeds)
        ]
        for job in jobs:
            print("\n".join(job.result()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
