"""The Pymunk backend: walls, doorway and robot body in a ``pymunk.Space``.

- walls are static zero-radius :class:`pymunk.Segment` shapes; the doorway is the gap between them;
- the robot is a kinematic body with a :class:`pymunk.Circle`;
- a custom pre-step sets the body's velocity from ``(v, θ)`` and its angular velocity from ``θ̇``,
  and applies friction and the speed caps to the speeds the robot will have if it does not collide;
- ``Space.step(1.0)`` integrates the position and heading;
- the revert rule asks Pymunk whether any wall lies strictly within one radius of the new centre
  (``Space.point_query_nearest`` with a wall-only :class:`pymunk.ShapeFilter`);
- sonars are ``Space.segment_query_first`` with a filter that excludes the robot.

Kinematic bodies are not pushed by the solver, so the solver's settings cannot change the result;
they are pinned anyway (no gravity, no damping, no sleeping, single-threaded) so the space is the same
on every machine.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from acquire_pymunk.backends.base import check_state, start_state
from acquire_pymunk.dynamics import RobotState, next_speeds, wrap_heading
from acquire_pymunk.scenario import Scenario

__all__ = ["ROBOT_CATEGORY", "WALL_CATEGORY", "PymunkSimulator"]

WALL_CATEGORY = 0b01
ROBOT_CATEGORY = 0b10


class PymunkSimulator:
    """SPEC §3 dynamics integrated by Pymunk.

    Args:
        scenario: the world.
    """

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self._params = scenario.dynamics
        self._actions = scenario.dynamics.action_table
        self._radius = scenario.robot.radius
        space = pymunk.Space(threaded=False)
        space.gravity = (0.0, 0.0)
        space.damping = 1.0
        space.iterations = 10
        space.sleep_time_threshold = math.inf
        space.idle_speed_threshold = 0.0
        space.collision_slop = 0.0
        space.collision_bias = 0.0
        self.walls: list[pymunk.Segment] = []
        for w in scenario.walls:
            seg = pymunk.Segment(space.static_body, (w.x0, w.y0), (w.x1, w.y1), 0.0)
            seg.filter = pymunk.ShapeFilter(categories=WALL_CATEGORY, mask=ROBOT_CATEGORY)
            self.walls.append(seg)
        self.body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.shape = pymunk.Circle(self.body, self._radius)
        self.shape.filter = pymunk.ShapeFilter(categories=ROBOT_CATEGORY, mask=WALL_CATEGORY)
        space.add(self.body, self.shape, *self.walls)
        self.space = space
        # Queries ask only about walls: the robot's own circle never answers a sonar or overlap test.
        self._walls_only = pymunk.ShapeFilter(mask=WALL_CATEGORY)
        self._v = 0.0
        self._omega = 0.0
        self._set_pose(start_state(scenario))

    def _set_pose(self, state: RobotState) -> None:
        self.body.position = (state.x, state.y)
        self.body.angle = state.theta
        self._v, self._omega = state.v, state.omega
        self.space.reindex_shapes_for_body(self.body)

    def reset(self, state: RobotState) -> None:
        """Put the robot in ``state``."""
        self._set_pose(check_state(self, state))

    @property
    def state(self) -> RobotState:
        """The robot's true state."""
        x, y = self.body.position
        return RobotState(x, y, self.body.angle, self._v, self._omega)

    def overlaps(self, x: float, y: float) -> bool:
        """Whether a robot disk at ``(x, y)`` overlaps a wall, by Pymunk's nearest-point query.

        Chipmunk returns a shape only when its distance is strictly below ``max_distance``: the
        SPEC's "distance < radius" rule.
        """
        return self.space.point_query_nearest((x, y), self._radius, self._walls_only) is not None

    def _pre_step(self, action: int) -> tuple[float, float]:
        """Set the body's velocities for this step; return the speeds it has after it if free."""
        a, alpha = self._actions[action]
        theta = self.body.angle
        v = self._v
        self.body.velocity = (v * math.cos(theta), v * math.sin(theta))
        self.body.angular_velocity = self._omega
        return next_speeds(v, self._omega, a, alpha, self._params)

    def step(self, action: int) -> bool:
        """Advance one step; return whether it collided."""
        body = self.body
        old = body.position
        free_speeds = self._pre_step(action)
        self.space.step(1.0)
        body.angle = wrap_heading(body.angle)
        collided = self.overlaps(*body.position)
        if collided:
            body.position = old
            self._v = self._omega = 0.0
        else:
            self._v, self._omega = free_speeds
        return collided

    def cast_rays(
        self, angles: np.ndarray, max_range: float, out: np.ndarray | None = None
    ) -> np.ndarray:
        """Sonar readings by ``Space.segment_query_first`` along each world-frame angle."""
        if out is None:
            out = np.empty(len(angles))
        x, y = self.body.position
        query = self.space.segment_query_first
        for i, angle in enumerate(angles):
            end = (x + max_range * math.cos(angle), y + max_range * math.sin(angle))
            hit = query((x, y), end, 0.0, self._walls_only)
            out[i] = max_range if hit is None else hit.alpha * max_range
        return out
