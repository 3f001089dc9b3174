"""The analytic reference simulator: the paper's equations with exact geometry.

The reference is :func:`acquire_pymunk.dynamics.step` over a :class:`~acquire_pymunk.geometry.WallSet`
(NumPy); by default the same operations run as compiled kernels (bit-identical, tested).
"""

from __future__ import annotations

import numpy as np

from acquire_pymunk.backends import _kernels
from acquire_pymunk.backends.base import check_state, start_state
from acquire_pymunk.dynamics import RobotState, step
from acquire_pymunk.scenario import Scenario

__all__ = ["AnalyticSimulator"]


class AnalyticSimulator:
    """SPEC §3 dynamics with exact point–segment distances and ray–segment intersections.

    Args:
        scenario: the world.
        kernels: run the compiled kernels (default: where numba is installed and
            ``ACQUIRE_PYMUNK_KERNELS`` is not ``numpy``); ``False`` runs the NumPy reference.
    """

    def __init__(self, scenario: Scenario, kernels: bool | None = None) -> None:
        self.scenario = scenario
        self.kernels = (
            _kernels.default_enabled() if kernels is None else kernels and _kernels.AVAILABLE
        )
        self._walls = w = scenario.wall_set
        self._params = p = scenario.dynamics
        self._radius = scenario.robot.radius
        self._table = p.action_table
        self._speeds = (1.0 - p.friction, p.max_speed, p.max_angular_speed, self._radius)
        self._point_walls = (w._bx, w._by, w._dx, w._dy, w._len2)
        self._ray_walls = (w._ax, w._ay, w._ex, w._ey)
        self._s = np.zeros(5)
        self._state = start_state(scenario)
        self._s[:] = self._state

    def reset(self, state: RobotState) -> None:
        """Put the robot in ``state``."""
        self._state = check_state(self, state)
        self._s[:] = self._state

    @property
    def state(self) -> RobotState:
        """The robot's true state."""
        if self.kernels:
            return RobotState(*self._s.tolist())
        return self._state

    @property
    def position(self) -> tuple[float, float]:
        """The robot's centre ``(x, y)``, feet."""
        if self.kernels:
            s = self._s
            return float(s[0]), float(s[1])
        return self._state.x, self._state.y

    def overlaps(self, x: float, y: float) -> bool:
        """Whether a robot disk centred at ``(x, y)`` overlaps a wall."""
        return self._walls.overlaps_disk(x, y, self._radius)

    def step(self, action: int) -> bool:
        """Advance one step; return whether it collided."""
        if self.kernels:
            a, alpha = self._table[action]
            return _kernels.analytic_step(self._s, a, alpha, *self._speeds, *self._point_walls)
        self._state, collided = step(self._state, action, self._params, self.overlaps)
        return collided

    def cast_rays(
        self, angles: np.ndarray, max_range: float, out: np.ndarray | None = None
    ) -> np.ndarray:
        """Distance to the nearest wall along each world-frame angle, capped at ``max_range``."""
        if out is None:
            out = np.empty(len(angles))
        if self.kernels:
            s = self._s
            return _kernels.cast_rays(s[0], s[1], angles, max_range, *self._ray_walls, out)
        out[...] = self._walls.cast(self._state.x, self._state.y, np.asarray(angles), max_range)
        return out
