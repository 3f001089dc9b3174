"""Where a step's time goes, layer by layer, against the floor of Chipmunk's own calls.

    python benchmarks/profile_step.py [--steps N]

One core, Pymunk backend, two_rooms. Each row is timed in compiled code (no Python between steps)
unless it says otherwise, and each layer's share is the difference to the row above it:

- ``chipmunk``: the Pymunk backend's calls alone (set the speeds, ``cpSpaceStep``, the revert
  query, five sonar queries), in a compiled loop: the floor;
- ``world``: the whole world step (``_world.env_step``: physics, room, food, every sensor);
- ``+ primitive``: the primitive learner on top (tile coding, the values, ε-greedy);
- ``+ 2 doorway macros``: their status, own values and intra-option update, without replay;
- ``+ replay``: the same with the default 4 replayed transitions per step;
- ``acquire``: the default acQuire learning from scratch (its clustering, and discovery in Python,
  whose share is timed separately around the Python steps).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numba
import numpy as np

import acquire_pymunk as ap
from acquire_pymunk import _world
from acquire_pymunk.backends import _chipmunk
from acquire_pymunk.experiments.registry import AGENT_KINDS
from acquire_pymunk.learning import run as run_module


@numba.njit(_nrt=False)
def _chipmunk_loop(s, ptr, info, actions, table, bearings, angles, out, radius):
    hits = 0
    for i in range(actions.shape[0]):
        a = actions[i]
        hits += _chipmunk.chipmunk_step(s, ptr, info, table[a, 0], table[a, 1], 0.9, 0.5,
                                        0.39269908169872414, radius)  # fmt: skip
        for k in range(angles.shape[0]):
            angles[k] = bearings[k] + s[2]
        _chipmunk.chipmunk_rays(s, ptr, info, angles, 30.0, out)
    return hits


@numba.njit(_nrt=False)
def _world_loop(actions, world):
    total = 0.0
    for i in range(actions.shape[0]):
        total += _world.env_step(actions[i], world)
    return total


def _actions(n: int) -> np.ndarray:
    from acquire_pymunk.validate import validation_action_probabilities

    p = validation_action_probabilities(13, 6)
    return np.random.default_rng(0).choice(13, size=n, p=p).astype(np.int64)


def chipmunk_us(steps: int) -> float:
    env = ap.ForagingEnv("two_rooms")
    env.reset(seed=0)
    sim = env.sim
    bearings = np.array(env.task.world.sonar[0])
    args = (sim.state_array, sim.pointers, sim.info, _actions(steps),
            np.array(env.scenario.dynamics.action_table), bearings, bearings.copy(),
            np.zeros(len(bearings)), env.scenario.robot.radius)  # fmt: skip
    _chipmunk_loop(*args[:3], args[3][:100], *args[4:])
    t0 = time.perf_counter()
    _chipmunk_loop(*args)
    return 1e6 * (time.perf_counter() - t0) / steps


def world_us(steps: int) -> float:
    env = ap.ForagingEnv("two_rooms")
    env.reset(seed=0)
    actions = _actions(steps)
    _world_loop(actions[:100], env.task.world)
    t0 = time.perf_counter()
    _world_loop(actions, env.task.world)
    return 1e6 * (time.perf_counter() - t0) / steps


def agent_us(kind, steps: int) -> tuple[float, float]:
    """µs per step of a run of ``kind`` (an AgentKind), and of it the share spent in Python's
    agent steps (discovery)."""
    env = ap.ForagingEnv("two_rooms")
    ap.run_agent(env, kind.build(env), 2_000, seed=1)  # warm-up
    agent = kind.build(env)
    python = [0.0]
    step = agent.step

    def timed(reward, obs):
        t = time.perf_counter()
        out = step(reward, obs)
        python[0] += time.perf_counter() - t
        return out

    agent.step = timed  # an instance attribute: the loop's check reads the class's step
    t0 = time.perf_counter()
    ap.run_agent(env, agent, steps, seed=0)
    total = time.perf_counter() - t0
    return 1e6 * total / steps, 1e6 * python[0] / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300_000)
    n = parser.parse_args().steps
    assert run_module.CHUNK > 0
    door = AGENT_KINDS["doorway"]
    no_replay = dataclasses.replace(door, learning=dataclasses.replace(door.learning,
                                                                       macro_replay=0))  # fmt: skip
    rows = [("chipmunk (set speeds, step, revert query, 5 sonars)", chipmunk_us(n), None)]
    rows.append(("world (+ room, food, sensors)", world_us(n), None))
    for label, kind in (
        ("+ primitive learner (tiles, values, choice)", AGENT_KINDS["primitive"]),
        ("+ 2 doorway macros, no replay", no_replay),
        ("+ replay of 4 transitions", door),
        ("acquire, learning from scratch (+ clustering, discovery)", AGENT_KINDS["acquire"]),
    ):
        rows.append((label, *agent_us(kind, n)))
    print(f"| layer ({n:,} steps) | µs/step | this layer | of which Python |")
    print("|---|---|---|---|")
    previous = 0.0
    for i, (label, us, py) in enumerate(rows):
        base = rows[4][1] if label.startswith("acquire") else previous
        share = us - base if i else us
        py_text = f"{py:.2f}" if py is not None else ""
        print(f"| {label} | {us:.2f} | {share:+.2f} | {py_text} |")
        previous = us


if __name__ == "__main__":
    main()
