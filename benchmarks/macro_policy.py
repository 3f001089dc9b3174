"""How good are the learnt macro policies? Each macro's greedy policy from random starts.

    python benchmarks/macro_policy.py [--scenario two_rooms] [--agent doorway] [--steps 300000]
        [--seeds 3] [--starts 200] [--set macro_gamma=0.95 ...] [--workers 2]

Trains an agent (a kind or an agent file, default the hand-coded ``doorway``; ``--set`` changes
its ``LearningConfig``) for ``--steps`` steps on ``--scenario``, then freezes it and runs each
macro whose subgoal lies in a room by its own greedy policy from ``--starts`` random poses in
that room (at rest, any heading; the food in another room), until its subgoal holds or the
macro timeout passes. The scripted forager's door-seeking runs from the same starts, toward the
same subgoal, as a yardstick. Prints, per seed and macro, the share of starts that reached the
subgoal, the mean steps of those that did, and the share that ended pressed against a wall (a
step into a wall ends at rest where it began, so a greedy policy that takes it again stays).
A macro whose subgoal holds in every room (``doorway_macros = "sides_shared"``, bands of
``subgoal_rooms = "any"``) runs from ``--starts`` poses spread over the rooms, those where it
may start (no scripted yardstick: the forager steers to the nearest doorway).
"""

from __future__ import annotations

import argparse
import ast
import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import acquire_pymunk as ap
from acquire_pymunk.experiments.agent_file import resolve_agent


def _starts(env, room, rng, n: int) -> list[dict]:
    s, margin = env.scenario, env.scenario.robot.radius + 0.2
    poses = []
    while len(poses) < n:
        x = rng.uniform(room.min[0] + margin, room.max[0] - margin)
        y = rng.uniform(room.min[1] + margin, room.max[1] - margin)
        if s.clearance(x, y) > margin and s.inside(x, y):
            poses.append({"x": x, "y": y, "theta": rng.uniform(0.0, 2 * math.pi)})
    return poses


def _run(env, agent, scripted, m, pose, food, timeout, who) -> tuple[int | None, bool]:
    """Steps to macro ``m``'s subgoal from ``pose`` (None: not within the timeout), and whether
    it ended against a wall."""
    obs, _ = env.reset(seed=0, options={"state": pose, "food": food})
    for k in range(timeout + 1):
        if agent.bank.reached(obs)[m]:
            return k, False
        if k == timeout:
            break
        if who == "macro":
            action = int(np.argmax(agent.bank.values(agent.macro_coder.indices(obs))[m]))
        else:  # the controller's first choice from this pose is its start
            action = scripted.start(obs) if k == 0 else scripted.step(0.0, obs)
        obs, *_ = env.step(action)
    x, y = env.sim.position
    return None, env.scenario.clearance(x, y) < env.scenario.robot.radius + 0.05


def evaluate(scenario: str, agent_spec: str, steps: int, seed: int, starts: int,
             changes: dict) -> list[str]:  # fmt: skip
    import dataclasses

    env = ap.ForagingEnv(scenario, backend="analytic")
    kind = resolve_agent(agent_spec)
    kind = dataclasses.replace(kind, learning=dataclasses.replace(kind.learning, **changes))
    agent = kind.build(env)
    record = ap.run_agent(env, agent, steps, seed)
    agent.learning = False
    scripted = ap.ScriptedForager(env.observation_names)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(99,)))
    rooms, timeout = env.scenario.rooms, kind.learning.macro_timeout
    lines = [f"seed {seed}: {record.total_reward:,.0f} food in {steps:,} steps"]
    for m, (goal, rec) in enumerate(zip(agent.bank.subgoals, agent.macros, strict=True)):
        r = getattr(goal, "room", -1)
        if r < 0:  # a subgoal of every room: from starts spread over the rooms it may start in
            trials = _every_room(env, agent, m, rng, starts)
            if not trials:
                continue
            lines.append(_line(rec.name, "macro", [
                _run(env, agent, scripted, m, p, food, timeout, "macro") for p, food in trials
            ]))  # fmt: skip
            continue
        food = list(rooms[(r + 1) % len(rooms)].centre)
        poses = _starts(env, rooms[r], rng, starts)
        for who in ("macro", "scripted"):
            ends = [_run(env, agent, scripted, m, p, food, timeout, who) for p in poses]
            lines.append(_line(rec.name, who, ends))
    return lines


def _every_room(env, agent, m, rng, starts: int) -> list[tuple[dict, list]]:
    """``starts`` poses spread over the rooms, those where macro ``m`` may start, each with the
    food in the next room."""
    rooms, trials = env.scenario.rooms, []
    for r, room in enumerate(rooms):
        food = list(rooms[(r + 1) % len(rooms)].centre)
        for pose in _starts(env, room, rng, max(1, starts // len(rooms))):
            obs, _ = env.reset(seed=0, options={"state": pose, "food": food})
            if agent.bank.available(obs)[m]:
                trials.append((pose, food))
    return trials


def _line(name: str, who: str, ends: list[tuple[int | None, bool]]) -> str:
    """One macro's reach: the share of starts that reached its subgoal, their mean steps, and
    the share that ended against a wall."""
    n = len(ends)
    taken = [k for k, _ in ends if k is not None]
    stuck = sum(wall for _, wall in ends)
    mean = f"{np.mean(taken):.1f}" if taken else "–"
    return (
        f"  {name:28s} {who:8s}: reached {len(taken) / n:4.0%} of {n} starts, "
        f"mean steps {mean:>5s}, against a wall {stuck / n:4.0%}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="two_rooms")
    parser.add_argument("--agent", default="doorway", help="an agent kind or agent file")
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
            pool.submit(evaluate, args.scenario, args.agent, args.steps, s, args.starts, changes)
            for s in range(args.seeds)
        ]
        for job in jobs:
            print("\n".join(job.result()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
