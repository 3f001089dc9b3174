"""The simulator protocol both backends implement, and the checks they share."""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np

from acquire_pymunk.dynamics import TWO_PI, RobotState
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.scenario import Scenario

__all__ = ["Simulator", "check_state", "start_state"]


@runtime_checkable
class Simulator(Protocol):
    """A robot world that steps the dynamics (``dynamics``) and casts sensor rays.

    The true state is for the task and for analysis; an agent sees only the task's observation.
    """

    scenario: Scenario

    def reset(self, state: RobotState) -> None:
        """Put the robot in ``state`` (checked with :func:`check_state`)."""
        ...

    def step(self, action: int) -> bool:
        """Advance one step with primitive ``action``; return whether it collided (and reverted)."""
        ...

    @property
    def state(self) -> RobotState:
        """The robot's true state."""
        ...

    @property
    def state_array(self) -> np.ndarray:
        """The state ``[x, y, θ, v, θ̇]`` as a float64 array that the simulator keeps current
        (the task's compiled step reads it, and updates it on a compiled backend)."""
        ...

    @property
    def position(self) -> tuple[float, float]:
        """The robot's centre ``(x, y)``, feet (cheaper than :attr:`state`)."""
        ...

    def overlaps(self, x: float, y: float) -> bool:
        """Whether a robot disk centred at ``(x, y)`` overlaps a wall."""
        ...

    def cast_rays(
        self, angles: np.ndarray, max_range: float, out: np.ndarray | None = None
    ) -> np.ndarray:
        """Distance from the robot's centre to the nearest wall along each world-frame angle.

        Args:
            angles: ray angles in radians, world frame.
            max_range: readings are capped here, feet.
            out: optional array to write into (shape of ``angles``).
        """
        ...


def start_state(scenario: Scenario) -> RobotState:
    """The scenario's start pose, at rest."""
    x, y = scenario.robot.start
    return RobotState(x, y, scenario.robot.heading, 0.0, 0.0)


def check_state(sim: Simulator, state: RobotState) -> RobotState:
    """Validate a state for ``sim``: finite, inside the world, clear of walls, speeds within caps.

    Raises:
        ConfigError: naming the field and the value.
    """
    state = RobotState(*(float(v) for v in state))
    for name, value in zip(RobotState._fields, state, strict=True):
        if not math.isfinite(value):
            raise ConfigError(f"state.{name}", value, "must be finite")
    scenario = sim.scenario
    if not scenario.inside(state.x, state.y):
        raise ConfigError("state", (state.x, state.y), "the robot's centre lies outside every room")
    if sim.overlaps(state.x, state.y):
        raise ConfigError(
            "state",
            (state.x, state.y),
            f"a robot of radius {scenario.robot.radius:g} there overlaps a wall",
        )
    if not 0.0 <= state.theta < TWO_PI:
        raise ConfigError("state.theta", state.theta, "must lie in [0, 2π)")
    dyn = scenario.dynamics
    if not 0.0 <= state.v <= dyn.max_speed:
        raise ConfigError("state.v", state.v, f"must lie in [0, {dyn.max_speed:g}]")
    if abs(state.omega) > dyn.max_angular_speed:
        raise ConfigError(
            "state.omega", state.omega, f"|omega| must not exceed {dyn.max_angular_speed:g}"
        )
    return state
