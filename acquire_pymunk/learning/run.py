"""The continuing-task loop: drive an agent in an environment for a number of steps and record it.

Memory grows only with what is recorded: one reward (float64, as the environment gave it: a
wrapper's scaled or shifted reward is kept exactly) and one running-macro index (int16) per step,
preallocated; per-step cost is constant in the step count.

On a :class:`~acquire_pymunk.ForagingEnv` of a compiled backend, with an agent of this package and no
observer but a :class:`~acquire_pymunk.discovery.SubgoalMap`, the steps run in one compiled loop
(``kernels.loop``: the world, the agent and the records), which hands Python the steps that need it
(discovery, pruning, a table to grow); anything else runs the Python loop, step by step, which is
the reference (a test compares the two on every backend and agent kind).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from acquire_pymunk.env import ForagingEnv
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.agents import Agent
from acquire_pymunk.learning.interface import checked_reward
from acquire_pymunk.learning.kernels.loop import EXIT_AGENT, EXIT_REFILL, MAP_NONE, Recorder
from acquire_pymunk.learning.options import MacroRecord

__all__ = ["RunRecord", "StepObserver", "run_agent"]


class StepObserver(Protocol):
    """Something that looks at every step for analysis (the agent never sees what it records)."""

    def observe(self, obs: np.ndarray, x: float, y: float, agent: Agent) -> None:
        """Called after every step (once the agent has seen it) with the observation and the
        robot's true position."""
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
    progress: Callable[[int], None] | None = None,
    progress_every: int = 10_000,
    resume: bool = False,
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
        progress: called with the number of steps done every ``progress_every`` steps and at the end.
        progress_every: steps between calls of ``progress``.
        resume: continue where ``env`` and ``agent`` are (a run that stopped, or a saved agent
            and env loaded again: ``saving``), without resetting or seeding either; ``seed`` is
            not used.
    """
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise ConfigError("steps", steps, "must be an integer >= 1")
    if (
        isinstance(progress_every, bool)
        or not isinstance(progress_every, int)
        or progress_every < 1
    ):
        raise ConfigError("progress_every", progress_every, "must be an integer >= 1")
    rewards = np.zeros(steps, dtype=np.float64)
    running = np.full(steps, -1, dtype=np.int16)
    positions = np.zeros((steps, 2)) if record_positions else None
    action = _resume(env, agent) if resume else _start(env, agent, seed)
    every = progress_every if progress is not None else steps
    run = _Run(env, agent, rewards, running, positions, list(observers))
    loop = run.compiled_loop()
    for start in range(0, steps, every):
        end = min(steps, start + every)
        if loop is not None:
            action = run.compiled(loop, start, end, action)
        else:
            action = run.python(start, end, action)
        if progress is not None:
            progress(end)
    dropped = list(getattr(agent, "dropped", []))
    return RunRecord(rewards, running, list(agent.macros), positions, dropped)


def _start(env, agent, seed) -> int:
    """Seed the agent, reset the env (streams spawned from ``SeedSequence(seed)``), first action."""
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    env_seed, agent_seed = root.spawn(2)
    agent.seed(agent_seed)
    obs, _ = env.reset(seed=int(env_seed.generate_state(1)[0]))
    return agent.start(obs)


def _resume(env, agent) -> int:
    """The action the agent chose last (a stateless controller chooses it again)."""
    action = getattr(agent, "pending_action", None)
    if action is not None:
        return int(action)
    if not isinstance(env.unwrapped, ForagingEnv):
        raise ConfigError("resume", type(agent).__name__, "needs an agent's pending_action")
    return agent.start(env.unwrapped.task.obs)


class _Run:
    """One run's loop: compiled (``kernels.loop``) where the env, the agent and the observers
    allow it, else in Python (the reference, for any Gymnasium env, agent and observer)."""

    def __init__(self, env, agent, rewards, running, positions, observers) -> None:
        self.env, self.agent, self.observers = env, agent, observers
        self.rewards, self.running, self.positions = rewards, running, positions
        if isinstance(env, ForagingEnv):  # no copy of the observation, no info dict
            self.advance, self.position = env.advance, env.position
        else:
            self.advance, self.position = _generic_step(env)

    def compiled_loop(self) -> Callable[..., tuple] | None:
        """The agent's compiled chunk, if the whole step can run compiled: a ``ForagingEnv``
        itself (not wrapped) on a compiled backend, an agent whose step the loop is, and no
        observer but the experiments' subgoal map."""
        from acquire_pymunk.discovery.inverse import SubgoalMap  # discovery builds on learning

        env, chunk = self.env, getattr(self.agent, "loop_chunk", None)
        if type(env) is not ForagingEnv or not env.task.compiled or chunk is None:
            return None
        if len(self.observers) > 1 or any(type(o) is not SubgoalMap for o in self.observers):
            return None
        return chunk()

    def python(self, start: int, end: int, action: int) -> int:
        """Steps ``start`` to ``end`` in Python; the next action."""
        agent, advance, running, rewards = self.agent, self.advance, self.running, self.rewards
        agent_step, observers, positions = agent.step, self.observers, self.positions
        need_position = positions is not None or bool(observers)
        for t in range(start, end):
            running[t] = agent.running_macro
            obs, reward = advance(action)
            if type(reward) is not float or reward - reward != 0.0:  # a wrapper's: anything
                reward = checked_reward(reward)
            if reward:
                rewards[t] = reward
            action = agent_step(reward, obs)
            if need_position:
                self._record(t, obs)
        return action

    def _record(self, t: int, obs: np.ndarray) -> None:
        x, y = self.position()
        if self.positions is not None:
            self.positions[t] = (x, y)
        for observer in self.observers:
            observer.observe(obs, x, y, self.agent)

    def compiled(self, chunk: Callable[..., tuple], start: int, end: int, action: int) -> int:
        """Steps ``start`` to ``end`` in the compiled loop, Python taking the steps it leaves;
        the next action."""
        env, agent = self.env, self.agent
        world, task = tuple(env.task.world), env.task
        t = start
        while t < end:  # Python regains control every CHUNK steps at least (Ctrl-C, signals)
            stop = min(end, t + CHUNK)
            t, action, status, reward = chunk(t, stop, action, world, self._recorder())
            agent.loop_synced()
            if status == EXIT_REFILL:
                agent.loop_refill()
                if task.draws:
                    task.stream.reserve()
                world = tuple(task.world)
            elif status == EXIT_AGENT:  # the world has stepped: the agent's step in Python
                action = agent.step(reward, task.obs)
                self._record(t, task.obs)
                t += 1
        return action

    def _recorder(self) -> tuple:
        smap = self.observers[0] if self.observers else None
        kind, counts = smap.loop_counts(self.agent) if smap else (MAP_NONE, _NO_COUNTS)
        flags = np.array([kind, self.positions is not None, self.env.task.draws], dtype=np.int64)
        return Recorder(
            self.rewards, self.running,
            self.positions if self.positions is not None else _NO_POSITIONS,
            counts, smap.grid if smap else _NO_GRID, flags,
        )  # fmt: skip


CHUNK = 1 << 16
"""Most steps the compiled loop takes in one call (about half a second)."""
_NO_POSITIONS = np.zeros((0, 2))
_NO_COUNTS = np.zeros((1, 1, 1), dtype=np.int32)
_NO_GRID = np.ones(5)


def _generic_step(env) -> tuple[Callable, Callable]:
    """``advance`` and ``position`` over any env whose ``info`` holds ``state`` (e.g. wrapped)."""
    last: list = [None]

    def advance(action: int) -> tuple[np.ndarray, float]:
        obs, reward, _, _, info = env.step(action)
        last[0] = info
        return obs, reward

    def position() -> tuple[float, float]:
        s = last[0]["state"]
        return s["x"], s["y"]

    return advance, position
