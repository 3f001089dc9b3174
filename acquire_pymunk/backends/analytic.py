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
    """The dynamics (``dynamics``) with exact point–segment distances and ray–segment intersections.

    Args:
        scenario: the world.
        kernels: run the compiled kernels (default: where numba is installed and
            ``ACQUIRE_PYMUNK_KERNELS`` is not ``numpy``); ``False`` runs the NumPy reference.
    """

    def __init__(self, scenario: Scenario, kernels: bool | None = None) -> None:
        self.scenario = scenario
        self.kernels = _kernels.default_enabled() if kernels is None else bool(kernels)
        self._walls = w = scenario.wall_set
        self._params = p = scenario.dynamics
        self._radius = scenario.robot.radius
        self._table = p.action_table
        self._speeds = (1.0 - p.friction, p.max_speed, p.max_angular_speed, self._radius)
        self._point_walls = (w._bx, w._by, w._dx, w._dy, w._len2)
        self._ray_walls = (w._ax, w._ay, w._ex, w._ey)
        self._s = np.array(start_state(scenario), dtype=np.float64)
        """The state ``[x, y, θ, v, θ̇]``, which the compiled step updates in place."""

    def reset(self, state: RobotState) -> None:
        """Put the robot in ``state``."""
        self._s[:] = check_state(self, state)

    @property
    def state(self) -> RobotState:
        """The robot's true state."""
        return RobotState(*self._s.tolist())

    @property
    def state_array(self) -> np.ndarray:
        """The state ``[x, y, θ, v, θ̇]`` itself (the compiled world step updates it)."""
        return self._s

    @property
    def position(self) -> tuple[float, float]:
        """The robot's centre ``(x, y)``, feet."""
        return float(self._s[0]), float(self._s[1])

    def overlaps(self, x: float, y: float) -> bool:
        """Whether a robot disk centred at ``(x, y)`` overlaps a wall."""
        return self._walls.overlaps_disk(x, y, self._radius)

    def step(self, action: int) -> bool:
        """Advance one step; return whether it collided."""
        if self.kernels:
            a, alpha = self._table[action]
            return _kernels.analytic_step(self._s, a, alpha, *self._speeds, *self._point_walls)
        state, collided = step(self.state, action, self._params, self.overlaps)
        self._s[:] = state
        return collided

    def cast_rays(
        self, angles: np.ndarray, max_range: float, out: np.ndarray | None = None
    ) -> np.ndarray:
        """Distance to the nearest wall along each world-frame angle, capped at ``max_range``."""
        if out is None:
            out = np.empty(len(angles))
        x, y = self._s[0], self._s[1]
        if self.kernels:
            return _kernels.cast_rays(x, y, angles, max_range, *self._ray_walls, out)
        out[...] = self._walls.cast(x, y, np.asarray(angles), max_range)
        return out
