"""The robot's equations of motion (paper §3.1; ``docs/design.md``, "Dynamics") as pure functions.

One step from ``(x, y, θ, v, θ̇)`` with action ``(a, θ̈)``:

1. proposed position ``x' = x + v·cos θ``, ``y' = y + v·sin θ``;
2. ``θ ← (θ + θ̇) mod 2π``;
3. if the disk at ``(x', y')`` overlaps a wall, the robot stays and ``v = θ̇ = 0``;
4. otherwise it moves, ``v ← clip((1 − μ)v + a, 0, v_max)``, ``θ̇ ← clip((1 − μ)θ̇ + θ̈, ±θ̇_max)``.

Both backends use :func:`propose_position`, :func:`wrap_heading` and :func:`next_speeds` (the
analytic backend's kernel compiles these same functions with numba), so their free motion is the
same floating-point computation.

>>> p = DynamicsParams()
>>> p.n_actions, p.action_names[1], p.action_names[12]
(13, 'linear-0.15', 'angular+0.15')
>>> s, hit = step(RobotState(5.0, 1.0, 0.0, 0.0, 0.0), 6, p, lambda x, y: False)
>>> hit, s.v
(False, 0.15)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

__all__ = [
    "MAX_ACCELERATIONS",
    "TWO_PI",
    "DynamicsParams",
    "RobotState",
    "next_speeds",
    "propose_position",
    "settle",
    "step",
    "wrap_heading",
]

TWO_PI = 2.0 * math.pi

PAPER_ACCELERATIONS = (-0.15, -0.10, -0.05, 0.05, 0.10, 0.15)


class RobotState(NamedTuple):
    """The robot's true state (for the simulator and analysis; the agent never sees it)."""

    x: float
    """Position x, in feet."""
    y: float
    """Position y, in feet."""
    theta: float
    """Heading, radians counter-clockwise from +x, in [0, 2π)."""
    v: float
    """Linear speed, feet per step, in [0, max_speed]."""
    omega: float
    """Rotational velocity θ̇, radians per step, in [−max_angular_speed, max_angular_speed]."""


MAX_ACCELERATIONS = 16
"""Most linear (and most angular) accelerations: each is an action the agents learn a value for."""


@dataclass(frozen=True)
class DynamicsParams:
    """Parameters of the equations of motion.

    The action set is derived: index 0 is "no acceleration", then one action per linear acceleration,
    then one per angular acceleration (the action order of ``docs/design.md``).
    """

    friction: float = 0.1
    """μ, the fraction of both speeds lost per step (dimensionless, in [0, 1])."""
    max_speed: float = 0.5
    """Cap on the linear speed, feet per step."""
    max_angular_speed: float = math.pi / 8
    """Cap on |θ̇|, radians per step."""
    linear_accelerations: tuple[float, ...] = PAPER_ACCELERATIONS
    """Non-zero linear accelerations, feet per step²."""
    angular_accelerations: tuple[float, ...] = PAPER_ACCELERATIONS
    """Non-zero angular accelerations, radians per step²."""

    def __post_init__(self) -> None:
        from acquire_pymunk.errors import ConfigError

        for name in ("friction", "max_speed", "max_angular_speed"):
            value = getattr(self, name)
            if not isinstance(value, float | int) or isinstance(value, bool):
                raise ConfigError(name, value, "must be a number")
            if not math.isfinite(value):
                raise ConfigError(name, value, "must be finite")
        if not 0.0 <= self.friction <= 1.0:
            raise ConfigError("friction", self.friction, "must lie in [0, 1]")
        if self.max_speed <= 0.0:
            raise ConfigError("max_speed", self.max_speed, "must be positive")
        if not 0.0 < self.max_angular_speed <= math.pi:
            raise ConfigError("max_angular_speed", self.max_angular_speed, "must lie in (0, π]")
        for name in ("linear_accelerations", "angular_accelerations"):
            values = getattr(self, name)
            if not isinstance(values, tuple):
                raise ConfigError(name, values, "must be a tuple of numbers")
            if not 1 <= len(values) <= MAX_ACCELERATIONS:
                raise ConfigError(
                    name,
                    list(values),
                    f"must list 1 to {MAX_ACCELERATIONS} non-zero accelerations "
                    "(with none, the robot could not move or turn)",
                )
            for i, a in enumerate(values):
                if not isinstance(a, float | int) or isinstance(a, bool) or not math.isfinite(a):
                    raise ConfigError(f"{name}[{i}]", a, "must be a finite number")
                if a == 0.0:
                    raise ConfigError(
                        f"{name}[{i}]", a, "zero is action 0 (no acceleration); list only non-zero"
                    )
            if len(set(values)) != len(values):
                raise ConfigError(name, values, "has duplicate values")

    @cached_property
    def action_table(self) -> tuple[tuple[float, float], ...]:
        """``(a, θ̈)`` per action index."""
        return (
            (0.0, 0.0),
            *((float(a), 0.0) for a in self.linear_accelerations),
            *((0.0, float(a)) for a in self.angular_accelerations),
        )

    @property
    def n_actions(self) -> int:
        """Number of primitive actions (13 for the paper)."""
        return 1 + len(self.linear_accelerations) + len(self.angular_accelerations)

    @cached_property
    def action_names(self) -> tuple[str, ...]:
        """Readable names per action index: ``none``, ``linear-0.15``, …, ``angular+0.15``."""
        return (
            "none",
            *(f"linear{a:+g}" for a in self.linear_accelerations),
            *(f"angular{a:+g}" for a in self.angular_accelerations),
        )


def propose_position(x: float, y: float, theta: float, v: float) -> tuple[float, float]:
    """Where the robot's centre would be after one step of free motion."""
    return x + v * math.cos(theta), y + v * math.sin(theta)


def wrap_heading(theta: float) -> float:
    """Wrap an angle to ``[0, 2π)``.

    ``%`` alone can return exactly 2π for a tiny negative input, hence the second test.

    >>> wrap_heading(-1e-17)
    0.0
    >>> wrap_heading(7.0) == 7.0 - TWO_PI
    True
    """
    theta %= TWO_PI
    return 0.0 if theta >= TWO_PI else theta


def capped_speeds(
    v: float, omega: float, a: float, alpha: float, keep: float, max_speed: float, cap: float
) -> tuple[float, float]:
    """:func:`next_speeds` on plain numbers, ``keep = 1 − μ`` (the form the kernels compile)."""
    return min(max(keep * v + a, 0.0), max_speed), min(max(keep * omega + alpha, -cap), cap)


def next_speeds(
    v: float, omega: float, a: float, alpha: float, params: DynamicsParams
) -> tuple[float, float]:
    """Speeds after a step without collision: friction, then the acceleration, then the caps."""
    keep = 1.0 - params.friction
    return capped_speeds(v, omega, a, alpha, keep, params.max_speed, params.max_angular_speed)


def settle(
    x: float, y: float, nx: float, ny: float, v: float, omega: float, hit: bool
) -> tuple[float, float, float, float]:
    """The end of a step, the revert-position rule: back at ``(x, y)`` at rest on a collision,
    else at ``(nx, ny)`` with the next speeds ``v, omega``; ``(x, y, v, θ̇)``."""
    if hit:
        return x, y, 0.0, 0.0
    return nx, ny, v, omega


def step(
    state: RobotState,
    action: int,
    params: DynamicsParams,
    overlaps: Callable[[float, float], bool],
) -> tuple[RobotState, bool]:
    """One step of the dynamics.

    Args:
        state: the state before the step.
        action: action index in ``range(params.n_actions)``.
        params: dynamics parameters.
        overlaps: whether a robot disk centred at ``(x, y)`` overlaps a wall.

    Returns:
        The new state and whether the step collided (and so was reverted).
    """
    a, alpha = params.action_table[action]
    x, y, theta, v, omega = state
    nx, ny = propose_position(x, y, theta, v)
    theta = wrap_heading(theta + omega)
    hit = overlaps(nx, ny)
    x, y, v, omega = settle(x, y, nx, ny, *next_speeds(v, omega, a, alpha, params), hit)
    return RobotState(x, y, theta, v, omega), hit
