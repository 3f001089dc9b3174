"""The continuing-task loop: drive an agent in an environment for a number of steps and record it.

Memory grows only with what is recorded: one reward (uint8) and one running-macro index (int16) per
step, preallocated; per-step cost is constant in the step count.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.agents import Agent
from acquire_pymunk.learning.options import MacroRecord

__all__ = ["RunRecord", "StepObserver", "run_agent"]


class StepObserver(Protocol):
    """Something that looks at every step for analysis (the agent never sees what it records)."""

    def observe(self, obs: np.ndarray, info: dict, agent: Agent) -> None:
        """Called after every environment step with its observation and info."""
        ...


@dataclass(frozen=True)
class RunRecord:
    """What :func:`run_agent` recorded."""

    rewards: np.ndarray
    """Reward of every step, shape ``(steps,)``."""
    running_macro: np.ndarray
    """Index of the macro that chose each step's action, ``-1`` for a primitive choice."""
    macros: list[MacroRecord]
    """The agent's macros at the end, with their execution and success counts."""
    positions: np.ndarray | None = None
    """True ``(x, y)`` per step, if requested (analysis only)."""
    dropped: list[MacroRecord] = field(default_factory=list)
    """Macros the agent created and later dropped (``auto`` filter), with the reason."""

    @property
    def total_reward(self) -> float:
        """Sum of the rewards."""
        return float(self.rewards.sum())

    def reward_per(self, window: int) -> np.ndarray:
        """Reward summed over consecutive windows of ``window`` steps (a partial tail is dropped)."""
        n = len(self.rewards) // window
        return self.rewards[: n * window].reshape(n, window).sum(axis=1, dtype=np.int64)


def run_agent(
    env,
    agent: Agent,
    steps: int,
    seed: int | np.random.SeedSequence = 0,
    *,
    record_positions: bool = False,
    observers: Sequence[StepObserver] = (),
) -> RunRecord:
    """Run ``agent`` in ``env`` for ``steps`` steps of the continuing task (no episodes).

    The environment and the agent get their own streams spawned from ``SeedSequence(seed)``.

    Args:
        env: a :class:`~acquire_pymunk.ForagingEnv` (or anything with its ``reset``/``step``).
        agent: the agent.
        steps: number of steps.
        seed: root seed.
        record_positions: also keep the robot's true position per step (``float64 × 2`` each).
        observers: called after every step (e.g. a :class:`~acquire_pymunk.discovery.SubgoalMap`).
    """
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise ConfigError("steps", steps, "must be an integer >= 1")
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    env_seed, agent_seed = root.spawn(2)
    agent.seed(agent_seed)
    rewards = np.zeros(steps, dtype=np.uint8)
    running = np.full(steps, -1, dtype=np.int16)
    positions = np.zeros((steps, 2)) if record_positions else None
    obs, _ = env.reset(seed=int(env_seed.generate_state(1)[0]))
    action = agent.start(obs)
    env_step, agent_step = env.step, agent.step
    for t in range(steps):
        running[t] = agent.running_macro
        obs, reward, _, _, info = env_step(action)
        if reward:
            rewards[t] = reward
        if positions is not None:
            s = info["state"]
            positions[t] = (s["x"], s["y"])
        action = agent_step(reward, obs)
        for observer in observers:
            observer.observe(obs, info, agent)
    dropped = list(getattr(agent, "dropped", []))
    return RunRecord(rewards, running, list(agent.macros), positions, dropped)
