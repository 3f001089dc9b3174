"""The analytic reference simulator: the paper's equations with exact geometry in NumPy."""

from __future__ import annotations

import numpy as np

from acquire_pymunk.backends.base import check_state, start_state
from acquire_pymunk.dynamics import RobotState, step
from acquire_pymunk.scenario import Scenario

__all__ = ["AnalyticSimulator"]


class AnalyticSimulator:
    """SPEC §3 dynamics with exact point–segment distances and ray–segment intersections.

    Args:
        scenario: the world.
    """

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self._walls = scenario.wall_set
        self._params = scenario.dynamics
        self._radius = scenario.robot.radius
        self._state = start_state(scenario)

    def reset(self, state: RobotState) -> None:
        """Put the robot in ``state``."""
        self._state = check_state(self, state)

    @property
    def state(self) -> RobotState:
        """The robot's true state."""
        return self._state

    def overlaps(self, x: float, y: float) -> bool:
        """Whether a robot disk centred at ``(x, y)`` overlaps a wall."""
        return self._walls.overlaps_disk(x, y, self._radius)

    def step(self, action: int) -> bool:
        """Advance one step; return whether it collided."""
        self._state, collided = step(self._state, action, self._params, self.overlaps)
        return collided

    def cast_rays(
        self, angles: np.ndarray, max_range: float, out: np.ndarray | None = None
    ) -> np.ndarray:
        """Distance to the nearest wall along each world-frame angle, capped at ``max_range``."""
        d = self._walls.cast(self._state.x, self._state.y, np.asarray(angles), max_range)
        if out is None:
            return d
        out[...] = d
        return out
