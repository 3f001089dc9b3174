"""The Simulator contract: every backend on every bundled scenario passes the same tests."""

from __future__ import annotations

import math

import numpy as np
import pymunk
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acquire_pymunk import ConfigError, RobotState, load_scenario, make_simulator, n_room_scenario
from acquire_pymunk.backends import Backend, Simulator, start_state
from acquire_pymunk.backends.pymunk_backend import PymunkSimulator
from acquire_pymunk.geometry import ray_segment_distance
from acquire_pymunk.scenario import RobotSpec
from acquire_pymunk.validate import random_free_state

from .conftest import BACKENDS, SCENARIOS


@pytest.fixture
def sim(scenario_name, backend) -> Simulator:
    return make_simulator(scenario_name, backend)


def test_is_a_simulator(sim):
    assert isinstance(sim, Simulator)


def test_starts_at_the_scenario_start(sim):
    assert sim.state == start_state(sim.scenario)


def test_reset_puts_the_robot_exactly_there(sim):
    rng = np.random.default_rng(3)
    for _ in range(5):
        state = random_free_state(sim.scenario, rng)._replace(v=0.3, omega=-0.2)
        sim.reset(state)
        assert sim.state == state


@pytest.mark.parametrize(
    "state,field",
    [
        (RobotState(5.0, 0.2, 0.0, 0.0, 0.0), "state"),  # inside the bottom wall
        (RobotState(-3.0, 5.0, 0.0, 0.0, 0.0), "state"),  # outside every room
        (RobotState(5.0, 5.0, 7.0, 0.0, 0.0), "state.theta"),
        (RobotState(5.0, 5.0, 0.0, 0.9, 0.0), "state.v"),
        (RobotState(5.0, 5.0, 0.0, 0.0, 1.0), "state.omega"),
        (RobotState(5.0, math.nan, 0.0, 0.0, 0.0), "state.y"),
    ],
)
def test_reset_rejects_a_bad_state(sim, state, field):
    with pytest.raises(ConfigError) as err:
        sim.reset(state)
    assert err.value.field == field


def test_collision_reverts_position_and_zeroes_speeds(sim):
    # Facing the bottom wall 0.6 ft from it, at top speed: the next centre would be 0.1 ft away.
    sim.reset(RobotState(5.0, 0.6, 3 * math.pi / 2, 0.5, 0.1))
    assert sim.step(6)
    s = sim.state
    assert (s.x, s.y, s.v, s.omega) == (5.0, 0.6, 0.0, 0.0)
    assert s.theta == pytest.approx(3 * math.pi / 2 + 0.1, abs=1e-15)


def test_touching_is_not_overlapping(sim):
    # distance exactly equal to the radius is allowed (the revert rule: overlap is distance < radius)
    sim.reset(RobotState(5.0, 1.0, 3 * math.pi / 2, 0.5, 0.0))
    assert not sim.step(0)
    assert sim.state.y == 0.5
    assert sim.step(0)  # now any further move down overlaps


def test_sonar_matches_brute_force_ray_casts(sim):
    rng = np.random.default_rng(11)
    bearings = np.array(sim.scenario.sensors.sonar_bearings)
    for _ in range(25):
        sim.reset(random_free_state(sim.scenario, rng))
        s = sim.state
        got = sim.cast_rays(bearings + s.theta, 30.0)
        for a, d in zip(bearings + s.theta, got, strict=True):
            want = min([ray_segment_distance(s.x, s.y, a, w, 30.0) for w in sim.scenario.walls])
            assert d == pytest.approx(min(want, 30.0), abs=1e-9)


def test_sonar_by_hand_in_two_rooms(backend):
    sim = make_simulator("two_rooms", backend)
    sim.reset(RobotState(5.0, 5.0, 0.0, 0.0, 0.0))
    rays = sim.cast_rays(np.radians([0.0, 30.0, -30.0, -135.0, 135.0]), 30.0)
    # 0 deg passes through the doorway to the far wall; ±30 deg hit the wall x = 10 above/below it
    np.testing.assert_allclose(
        rays,
        [
            15.0,
            5 / math.cos(math.pi / 6),
            5 / math.cos(math.pi / 6),
            5 * math.sqrt(2),
            5 * math.sqrt(2),
        ],
        atol=1e-12,
    )
    np.testing.assert_allclose(sim.cast_rays(np.array([0.0]), 7.0), [7.0])  # capped at the range


def test_sonar_and_collision_at_an_obstacle(backend):
    sim = make_simulator("gaps", backend)
    sim.reset(RobotState(6.0, 3.0, 0.0, 0.0, 0.0))  # west of A's barrier (x in [8, 8.5])
    rays = sim.cast_rays(np.radians([0.0, 90.0, 180.0]), 30.0)
    np.testing.assert_allclose(rays, [2.0, 7.0, 6.0], atol=1e-12)  # the barrier's face
    sim.reset(RobotState(7.5, 3.0, 0.0, 0.5, 0.0))  # touching it, driving into it
    assert sim.step(0) and sim.state.x == 7.5 and sim.state.v == 0.0  # reverted
    sim.reset(RobotState(7.5, 7.5, 0.0, 0.5, 0.0))  # before its gap: free to pass
    assert not sim.step(0) and sim.state.x > 7.5


def test_free_motion_matches_closed_forms(backend):
    big = n_room_scenario(2, room_size=1000.0, robot=RobotSpec(start=(500.0, 500.0), heading=0.3))
    sim = make_simulator(big, backend)
    for n in range(1, 30):
        assert not sim.step(4)  # +0.05: v_n = 0.05 (1 - 0.9^n) / 0.1, never reaching the cap
        assert sim.state.v == pytest.approx(0.05 * (1 - 0.9**n) / 0.1, abs=1e-12)
    v0, x0, y0 = sim.state.v, sim.state.x, sim.state.y
    for _ in range(50):
        sim.step(0)
    dist = sum(v0 * 0.9**i for i in range(50))
    assert sim.state.x == pytest.approx(x0 + dist * math.cos(0.3), abs=1e-12)
    assert sim.state.y == pytest.approx(y0 + dist * math.sin(0.3), abs=1e-12)


def test_backends_agree_exactly_in_free_motion():
    big = n_room_scenario(2, room_size=1000.0, robot=RobotSpec(start=(500.0, 500.0)))
    a, p = make_simulator(big, Backend.ANALYTIC), make_simulator(big, Backend.PYMUNK)
    rng = np.random.default_rng(5)
    for action in rng.integers(0, 13, size=3000).tolist():
        assert a.step(action) == p.step(action) is False
        assert a.state == p.state  # bit-for-bit, not just within 1e-12


def test_pymunk_distance_is_bit_identical_to_the_analytic_one():
    s = load_scenario("four_rooms")
    p = PymunkSimulator(s)
    rng = np.random.default_rng(0)
    walls_only = pymunk.ShapeFilter(mask=1)
    for x, y in rng.uniform(-1.0, 21.0, size=(2000, 2)):
        info = p.space.point_query_nearest((x, y), math.inf, walls_only)
        assert info.distance == s.wall_set.distances(x, y).min()


def test_pymunk_space_is_pinned():
    p = PymunkSimulator(load_scenario("two_rooms"))
    assert p.space.gravity == (0.0, 0.0)
    assert p.space.damping == 1.0
    assert p.space.threaded is False
    assert p.body.body_type == pymunk.Body.KINEMATIC
    assert len(p.walls) == len(p.scenario.walls)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("scenario_name", SCENARIOS)
@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.data())
def test_robot_stays_in_the_world_and_clear_of_walls(backend, scenario_name, data):
    sim = _cached_sim(scenario_name, backend)
    seed = data.draw(st.integers(0, 2**32 - 1), label="start seed")
    sim.reset(random_free_state(sim.scenario, np.random.default_rng(seed)))
    actions = data.draw(st.lists(st.integers(0, 12), min_size=1, max_size=300), label="actions")
    r = sim.scenario.robot.radius
    for action in actions:
        before = sim.state
        collided = sim.step(action)
        after = sim.state
        assert sim.scenario.inside(after.x, after.y)
        assert sim.scenario.clearance(after.x, after.y) >= r
        if collided:
            assert (after.x, after.y) == (before.x, before.y)
            assert after.v == 0.0 and after.omega == 0.0


_SIMS: dict[tuple[str, str], Simulator] = {}


def _cached_sim(scenario_name: str, backend: str) -> Simulator:
    key = (scenario_name, backend)
    if key not in _SIMS:
        _SIMS[key] = make_simulator(scenario_name, backend)
    return _SIMS[key]


def test_unknown_backend_is_a_clear_error():
    with pytest.raises(ConfigError, match=r"backend = 'box2d'.*'analytic', 'pymunk'"):
        make_simulator("two_rooms", "box2d")
