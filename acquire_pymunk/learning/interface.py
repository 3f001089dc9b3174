"""The interface every agent implements, and the observation checks of this package's agents."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.options import MacroRecord
from acquire_pymunk.scenario import Scenario

__all__ = ["Agent", "admissible_bounds", "checked_observation", "checked_reward"]


@runtime_checkable
class Agent(Protocol):
    """The continuing-task interface every agent implements."""

    macros: list[MacroRecord]
    """Records of the agent's macros (empty for agents without)."""
    running_macro: int
    """Index of the macro that chose the last action, or -1."""

    def seed(self, seed: np.random.SeedSequence) -> None:
        """Reset the agent's random generator."""
        ...

    def start(self, obs: np.ndarray) -> int:
        """First action, from the first observation."""
        ...

    def step(self, reward: float, obs: np.ndarray) -> int:
        """Learn from the reward and new observation; return the next primitive action."""
        ...


def admissible_bounds(scenario: Scenario, names: tuple[str, ...]) -> np.ndarray:
    """``(2, len(names))``: the range an agent accepts of each observation entry: the scenario's
    observation space widened by its width on each side (noise passes; a value that no sensor
    can give, or one that is not finite, does not). Entries the scenario's space does not name
    may be any finite number."""
    from acquire_pymunk.task import observation_bounds, observation_names

    big = np.finfo(np.float64).max
    out = np.array([[-big] * len(names), [big] * len(names)])
    if tuple(names) == observation_names(scenario):
        low, high = observation_bounds(scenario)
        width = high - low
        out[0], out[1] = low - width, high + width
    return out


def checked_observation(obs: object, bounds: np.ndarray, names: tuple[str, ...]) -> np.ndarray:
    """``obs`` as a contiguous float64 vector within ``bounds``.

    Raises:
        ConfigError: naming the entry (or the length) that is wrong.
    """
    try:
        x = np.ascontiguousarray(obs, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError("observation", obs, "must be a vector of numbers") from None
    if x.shape != (bounds.shape[1],):
        raise ConfigError(
            "observation",
            f"shape {x.shape}",
            f"must have {bounds.shape[1]} entries ({names[:3]} …)",
        )
    bad = ~((bounds[0] <= x) & (x <= bounds[1]))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ConfigError(
            f"observation[{names[k]}]", float(x[k]),
            f"must be finite and within [{bounds[0, k]:g}, {bounds[1, k]:g}]",
        )  # fmt: skip
    return x


def checked_reward(value: object) -> float:
    """A reward as a float, or a ConfigError: it must be a finite real number (an environment
    or wrapper may return anything)."""
    if isinstance(value, complex | np.complexfloating):
        raise ConfigError("reward", value, "must be a finite number")
    try:
        reward = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise ConfigError("reward", value, "must be a finite number") from None
    if reward - reward != 0.0:
        raise ConfigError("reward", value, "must be a finite number")
    return reward
