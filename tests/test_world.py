"""The compiled world step (``_world``): CPython's arithmetic bit for bit (hypot: 3.12's), the same task whoever moves
the robot, and the food's draws as NumPy's ``Generator`` makes them."""

from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import acquire_pymunk as ap
from acquire_pymunk import _world
from acquire_pymunk.backends import AnalyticSimulator, PymunkSimulator
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning import RandomStream
from acquire_pymunk.scenario import RespawnRule
from acquire_pymunk.task import ForagingTask

finite = st.floats(allow_nan=False, allow_infinity=False)


def _hypot_312(x: float, y: float) -> float:
    """CPython 3.12's ``math.hypot`` of two finite numbers, in Python (``dl_mul``'s fma as
    Dekker's exact product; 3.10 and 3.11 use an older rule that can differ in the last bit)."""

    def two_product(a, b):
        z, c = a * b, 134217729.0
        t = c * a
        ah = t - (t - a)
        al = a - ah
        t = c * b
        bh = t - (t - b)
        bl = b - bh
        return z, ah * bh - z + ah * bl + al * bh + al * bl

    big = max(abs(x), abs(y))
    if big == 0.0:
        return big
    _, e = math.frexp(big)
    if e < -1023:
        tiny = 2.2250738585072014e-308
        return tiny * _hypot_312(x / tiny, y / tiny)
    scale = math.ldexp(1.0, -e)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (abs(x), abs(y)):
        hi, lo = two_product(v * scale, v * scale)
        s = csum + hi
        frac2 += (csum - s) + hi
        csum = s
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = two_product(-h, h)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    h += (csum - 1.0 + (frac1 + frac2)) / (2.0 * h)
    return h / scale


@given(finite, finite)
@settings(max_examples=2000, deadline=None)
def test_hypot_is_cpython_312s(x, y):
    """The compiled hypot is CPython 3.12's (and later's) ``math.hypot``, on every Python: the
    task's distances do not depend on the interpreter."""
    expected = math.hypot(x, y) if sys.version_info >= (3, 12) else _hypot_312(x, y)
    assert _world.hypot(x, y) == expected


def test_python_311s_hypot_differs_in_the_last_bit_where_it_rounds_otherwise():
    assert _world.hypot(0.18, 0.075) == _hypot_312(0.18, 0.075) == 0.19499999999999998
    if sys.version_info < (3, 12):
        assert math.hypot(0.18, 0.075) == 0.195


def test_hypot_is_cpythons_where_the_task_uses_it():
    rng = np.random.default_rng(0)
    pairs = np.concatenate([rng.uniform(-40, 40, (20000, 2)), rng.normal(0, 1e-6, (2000, 2))])
    got = [_world.hypot(x, y) for x, y in pairs.tolist()]
    assert got == [math.hypot(x, y) for x, y in pairs.tolist()]
    for x, y in ((0.0, 0.0), (math.inf, 1.0), (1.0, -math.inf), (5e-324, 5e-324), (1e308, 1e308)):
        assert _world.hypot(x, y) == math.hypot(x, y)
    assert math.isnan(_world.hypot(math.nan, 1.0))


@given(finite, st.floats(min_value=1e-300, max_value=1e300))
@settings(max_examples=2000, deadline=None)
def test_remainder_is_ieees(x, y):
    assert _world.remainder(x, y) == math.remainder(x, y)


def test_remainder_rounds_halfway_to_the_even_multiple():
    for n in range(-6, 7):
        x = (n + 0.5) * 2.0
        assert _world.remainder(x, 2.0) == math.remainder(x, 2.0)


@given(st.floats(min_value=-1e6, max_value=1e6))
def test_bearings_wrap_into_the_half_open_circle(angle):
    b = _world.wrap_bearing(angle)
    assert -math.pi < b <= math.pi
    assert math.isclose(math.cos(b), math.cos(angle), abs_tol=1e-6)


def _python_sim(scenario, backend):
    if backend == "pymunk":
        return PymunkSimulator(scenario, compiled=False)
    return AnalyticSimulator(scenario, kernels=False)


@pytest.mark.parametrize("respawn", list(RespawnRule))
def test_one_compiled_step_is_the_task_over_a_python_simulator(backend, scenario_name, respawn):
    """The compiled step (physics, food, sonars, sensors in one call) gives the observations
    the Python simulator gives between the same compiled rules, eating included."""
    s = ap.load_scenario(scenario_name)
    if s.obstacles and respawn is RespawnRule.RANDOM_POINT:
        pytest.skip("random_point food is refused beside obstacles")
    s = s.replace(food=dataclasses.replace(s.food, respawn=respawn))
    fast = ForagingTask(ap.make_simulator(s, backend))
    slow = ForagingTask(_python_sim(s, backend))
    assert fast.compiled and not slow.compiled
    forager = ap.ScriptedForager(fast.names)
    obs = fast.reset(np.random.default_rng(3))
    np.testing.assert_array_equal(obs, slow.reset(np.random.default_rng(3)))
    rewards = 0.0
    forager.start(obs)
    for t in range(4000):
        action = forager.step(0.0, obs) if t % 7 else t % 13
        reward = fast.step(action)
        assert reward == slow.step(action)
        rewards += reward
        obs = fast.obs
        np.testing.assert_array_equal(obs, slow.obs)
        assert (fast.food, fast.room, fast.collided, fast.ate) == (
            slow.food, slow.room, slow.collided, slow.ate,
        )  # fmt: skip
        assert fast.sim.state == slow.sim.state
    if scenario_name == "two_rooms":
        assert rewards > 5  # the rollout does eat


def test_the_food_reappears_as_numpys_generator_draws_it():
    """Respawns draw ``integers(rooms - 1)`` and then two ``uniform`` from the env's generator,
    in that order (a reference written with NumPy's own calls)."""
    s = ap.load_scenario("four_rooms")
    s = s.replace(food=dataclasses.replace(s.food, respawn=RespawnRule.RANDOM_POINT))
    env = ap.ForagingEnv(s, backend="analytic")
    env.reset(seed=11)
    reference = np.random.default_rng(11)  # what gymnasium seeds np_random with
    margin = 2.0 * s.robot.radius
    for _ in range(200):
        x, y = env.position()
        state = env.sim.state
        env.reset(options={"state": state._asdict(), "food": [x, y]})  # food under the robot
        _, reward, _, _, info = env.step(0)
        assert reward == 1.0 and info["ate"]
        others = [r for r in range(s.n_rooms) if r != info["room"]]
        target = s.rooms[others[int(reference.integers(len(others)))]]
        fx = float(reference.uniform(target.min[0] + margin, target.max[0] - margin))
        fy = float(reference.uniform(target.min[1] + margin, target.max[1] - margin))
        assert info["food"] == (fx, fy)


def test_a_generator_of_32_bit_outputs_is_refused_by_name():
    with pytest.raises(ConfigError, match="MT19937"):
        RandomStream(np.random.MT19937(0))


def test_a_stream_over_a_generator_continues_its_buffered_half():
    g = np.random.default_rng(5)
    g.integers(7)  # NumPy now holds the upper half of a 64-bit output
    twin = np.random.default_rng(5)
    twin.integers(7)
    stream = RandomStream(g.bit_generator)
    stream.reserve()
    from acquire_pymunk.learning.kernels import draws

    got = [draws.integers(stream.raw, stream.state, 9) for _ in range(50)]
    assert got == [int(twin.integers(9)) for _ in range(50)]
