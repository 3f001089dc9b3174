"""Where a learner's steps go: how often the food is in another room, and where the robot is then.

    python benchmarks/food_elsewhere.py [--agent primitive|doorway] [--steps 300000] [--seeds 4]
        [--last 100000] [--workers 2]

Runs the agent (default configuration) on two_rooms and, over the last ``--last`` steps, reports
the share of steps with the food in another room than the robot (``food_eaten_in_room``), how
often the food is visible through the wall then, and how often the robot is then against the
shared wall outside the doorway (within 1.2 ft of x = 10 with y outside the door's span), the
"steer to the food through the wall" trap. The first share says how much of the task is getting
to the other room.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

import numpy as np

import acquire_pymunk as ap


class _Log:
    """A step observer keeping (x, y, food elsewhere, food visible) per step."""

    def __init__(self, names: tuple[str, ...], steps: int) -> None:
        self.away, self.visible = names.index("food_eaten_in_room"), names.index("food_visible")
        self.rows = np.zeros((steps, 4))
        self.t = 0

    def observe(self, obs: np.ndarray, x: float, y: float, agent: object) -> None:
        self.rows[self.t] = (x, y, obs[self.away], obs[self.visible])
        self.t += 1


def measure(agent_kind: str, steps: int, last: int, seed: int) -> str:
    env = ap.ForagingEnv("two_rooms", backend="analytic")
    names, n = env.observation_names, int(env.action_space.n)
    kinds = {"primitive": ap.PrimitiveQAgent, "doorway": ap.DoorwayMacroAgent}
    agent = kinds[agent_kind](env.scenario, names, n)
    log = _Log(names, steps)
    record = ap.run_agent(env, agent, steps, seed, observers=[log])
    rows = log.rows[-last:]
    away = rows[:, 2] > 0.5
    door = env.scenario.doors[0]
    half = door.width / 2
    at_wall = (np.abs(rows[:, 0] - door.center[0]) < 1.2) & (
        np.abs(rows[:, 1] - door.center[1]) > half
    )
    return (
        f"{agent_kind} seed {seed}: {record.total_reward:,.0f} food "
        f"({record.rewards[-last:].sum():,} in the last {last:,} steps); food in the other room "
        f"{away.mean():.0%} of those steps, visible then {_share(rows[away, 3] > 0.5)}, robot at "
        f"the shared wall then {_share(at_wall[away])} (with the food here "
        f"{_share(at_wall[~away])})"
    )


def _share(mask: np.ndarray) -> str:
    return f"{mask.mean():.0%}" if mask.size else "–"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agent", choices=["primitive", "doorway"], default="primitive")
    parser.add_argument("--steps", type=int, default=300_000)
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--last", type=int, default=100_000)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    last = min(args.last, args.steps)
    with ProcessPoolExecutor(args.workers) as pool:
        jobs = [pool.submit(measure, args.agent, args.steps, last, s) for s in range(args.seeds)]
        for job in jobs:
            print(job.result())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
