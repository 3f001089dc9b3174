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

The hot path (``direct=True``, the default) makes the same Chipmunk calls as the wrapper methods
(``cpSpaceStep``, ``cpSpacePointQueryNearest``, ``cpSpaceSegmentQueryFirst``, the body setters)
through Pymunk's own cffi binding, with preallocated query structs: the wrappers build a ``Vec2d``,
a query-info object and a shape lookup per call, which cost four times the query itself. The
wrapper path (``direct=False``) is kept; a test checks both give identical trajectories and sonars.
"""

from __future__ import annotations

import functools
import logging
import math

import numpy as np
import pymunk
from pymunk._chipmunk_cffi import ffi, lib

from acquire_pymunk.backends import _chipmunk
from acquire_pymunk.backends.base import check_state, start_state
from acquire_pymunk.dynamics import RobotState, next_speeds, wrap_heading
from acquire_pymunk.scenario import Scenario

__all__ = ["ROBOT_CATEGORY", "WALL_CATEGORY", "PymunkSimulator", "compiled_agrees"]

log = logging.getLogger("acquire_pymunk")

WALL_CATEGORY = 0b01
ROBOT_CATEGORY = 0b10


class PymunkSimulator:
    """The dynamics (``dynamics``) integrated by Pymunk.

    Args:
        scenario: the world.
        direct: call Chipmunk through Pymunk's cffi binding (the same calls, fewer Python objects);
            ``False`` uses the wrapper methods throughout.
        compiled: make the direct path's calls from compiled code (default: where
            :func:`compiled_agrees`); needs ``direct``.
    """

    def __init__(
        self, scenario: Scenario, direct: bool = True, compiled: bool | None = None
    ) -> None:
        self.scenario = scenario
        self.direct = direct
        self.compiled = bool(direct and (compiled_agrees() if compiled is None else compiled))
        self._params = p = scenario.dynamics
        self._actions = p.action_table
        self._radius = scenario.robot.radius
        self._speeds = (1.0 - p.friction, p.max_speed, p.max_angular_speed, self._radius)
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
        self._s = np.zeros(5)
        """The state ``[x, y, θ, v, θ̇]``, mirrored from the body after every step (the compiled
        step updates both)."""
        self.info = np.zeros((2, 6))
        """The compiled queries' out-structs: a ``cpPointQueryInfo`` and a ``cpSegmentQueryInfo``."""
        self._bind()
        self._set_pose(start_state(scenario))

    def _bind(self) -> None:
        """Chipmunk pointers and query structs (not picklable: rebuilt)."""
        self._space_ptr = self.space._space
        self._body_ptr = self.body._body
        self._point_info = ffi.new("cpPointQueryInfo *")
        self._segment_info = ffi.new("cpSegmentQueryInfo *")
        self.pointers = _chipmunk.bind(self.space, self.body, self._walls_only)
        """The compiled calls' addresses and pointers (``_chipmunk.bind``)."""

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        for key in ("_space_ptr", "_body_ptr", "_point_info", "_segment_info", "pointers"):
            del state[key]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind()

    def _set_pose(self, state: RobotState) -> None:
        self.body.position = (state.x, state.y)
        self.body.angle = state.theta
        self._s[:] = (*self.body.position, self.body.angle, state.v, state.omega)
        self.space.reindex_shapes_for_body(self.body)

    def reset(self, state: RobotState) -> None:
        """Put the robot in ``state``."""
        self._set_pose(check_state(self, state))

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
        """Whether a robot disk at ``(x, y)`` overlaps a wall, by Pymunk's nearest-point query.

        Chipmunk returns a shape only when its distance is strictly below ``max_distance``: the
        revert rule, "distance < radius".
        """
        return self.space.point_query_nearest((x, y), self._radius, self._walls_only) is not None

    def _pre_step(self, action: int) -> tuple[float, float]:
        """Set the body's velocities for this step; return the speeds it has after it if free."""
        a, alpha = self._actions[action]
        theta = self.body.angle
        v, omega = float(self._s[3]), float(self._s[4])
        self.body.velocity = (v * math.cos(theta), v * math.sin(theta))
        self.body.angular_velocity = omega
        return next_speeds(v, omega, a, alpha, self._params)

    def step(self, action: int) -> bool:
        """Advance one step; return whether it collided."""
        if self.compiled:
            a, alpha = self._actions[action]
            return _chipmunk.step(self._s, self.pointers, self.info, a, alpha, *self._speeds)
        if not self.direct:
            collided = self._step_wrapped(action)
            self._s[:3] = (*self.body.position, self.body.angle)
            return collided
        return self._step_direct(action)

    def _step_direct(self, action: int) -> bool:
        """:meth:`step` through Pymunk's cffi binding (the reference for the compiled step)."""
        a, alpha = self._actions[action]
        body = self._body_ptr
        x, y, theta, v, omega = self._s.tolist()
        # the pre-step: velocities for Chipmunk's integrator
        lib.cpBodySetVelocity(body, (v * math.cos(theta), v * math.sin(theta)))
        lib.cpBodySetAngularVelocity(body, omega)
        lib.cpSpaceStep(self._space_ptr, 1.0)
        p = lib.cpBodyGetPosition(body)
        nx, ny = p.x, p.y
        theta = wrap_heading(lib.cpBodyGetAngle(body))
        lib.cpBodySetAngle(body, theta)
        self._s[2] = theta
        hit = lib.cpSpacePointQueryNearest(
            self._space_ptr, (nx, ny), self._radius, self._walls_only, self._point_info
        )
        if hit != ffi.NULL:  # the revert rule
            lib.cpBodySetPosition(body, (x, y))
            self._s[3:] = 0.0
            return True
        self._s[:2] = nx, ny
        self._s[3:] = next_speeds(v, omega, a, alpha, self._params)
        return False

    def _step_wrapped(self, action: int) -> bool:
        """:meth:`step` through Pymunk's wrapper methods (the reference for the direct path)."""
        body = self.body
        old = body.position
        free_speeds = self._pre_step(action)
        self.space.step(1.0)
        body.angle = wrap_heading(body.angle)
        collided = self.overlaps(*body.position)
        if collided:
            body.position = old
            self._s[3:] = 0.0
        else:
            self._s[3:] = free_speeds
        return collided

    def cast_rays(
        self, angles: np.ndarray, max_range: float, out: np.ndarray | None = None
    ) -> np.ndarray:
        """Sonar readings by ``Space.segment_query_first`` along each world-frame angle."""
        if out is None:
            out = np.empty(len(angles))
        if self.compiled:
            return _chipmunk.rays(self._s, self.pointers, self.info, angles, max_range, out)
        x, y = self.position
        if self.direct:
            query_first, space, info = (
                lib.cpSpaceSegmentQueryFirst,
                self._space_ptr,
                self._segment_info,
            )
            walls, start = self._walls_only, (x, y)
            for i, angle in enumerate(angles.tolist()):
                end = (x + max_range * math.cos(angle), y + max_range * math.sin(angle))
                # a miss leaves alpha at 1: the reading is then max_range, as in the wrapper path
                query_first(space, start, end, 0.0, walls, info)
                out[i] = info.alpha * max_range
            return out
        query = self.space.segment_query_first
        for i, angle in enumerate(angles):
            end = (x + max_range * math.cos(angle), y + max_range * math.sin(angle))
            hit = query((x, y), end, 0.0, self._walls_only)
            out[i] = max_range if hit is None else hit.alpha * max_range
        return out


@functools.cache
def compiled_agrees() -> bool:
    """Whether the compiled Chipmunk calls (``backends._chipmunk``) give exactly what the direct
    path gives, on the bundled two-room world over 400 steps of random actions (reverts
    included): once per process; ``False`` (with a warning) keeps the direct path."""
    if not _chipmunk.usable():
        return False
    from acquire_pymunk.scenario import load_scenario

    scenario = load_scenario("two_rooms")
    try:
        ok = _agree(
            PymunkSimulator(scenario, compiled=True), PymunkSimulator(scenario, compiled=False)
        )
    except Exception as err:  # pragma: no cover - a platform whose convention differs
        log.warning("compiled Chipmunk calls failed (%s): using the direct path", err)
        return False
    if not ok:  # pragma: no cover - as above
        log.warning("compiled Chipmunk calls disagree with Pymunk here: using the direct path")
    return ok


def _agree(compiled: PymunkSimulator, direct: PymunkSimulator) -> bool:
    rng = np.random.default_rng(0)
    bearings = np.array(compiled.scenario.sensors.sonar_bearings)
    n, forward = compiled.scenario.dynamics.n_actions, int(np.argmax(compiled._actions, axis=0)[0])
    actions = np.where(rng.random(400) < 0.5, forward, rng.integers(n, size=400))  # walls get hit
    for action in actions.tolist():
        hit = compiled.step(action)
        if hit != direct.step(action) or not np.array_equal(compiled._s, direct._s):
            return False
        angles = bearings + compiled._s[2]
        if not np.array_equal(compiled.cast_rays(angles, 8.0), direct.cast_rays(angles, 8.0)):
            return False
        if compiled.body.position != direct.body.position:
            return False
    return True
