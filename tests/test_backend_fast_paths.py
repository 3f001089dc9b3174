"""The backends' fast paths (compiled analytic kernels, direct Chipmunk calls) change nothing.

Each is compared step by step with its reference, on every bundled scenario: the same collision
decisions, bit-identical states and bit-identical sonar readings.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import acquire_pymunk as ap
from acquire_pymunk.backends import AnalyticSimulator, PymunkSimulator
from acquire_pymunk.validate import validation_action_probabilities
from tests.conftest import TWINS

SCENARIOS = [n for n in ap.bundled_scenarios() if n not in TWINS]  # geometry: the twin's


def _roll(fast, slow, scenario, steps: int, seed: int = 0) -> int:
    probs = validation_action_probabilities(13, 6)
    actions = np.random.default_rng(seed).choice(13, size=steps, p=probs).tolist()
    bearings = np.array(scenario.sensors.sonar_bearings)
    collisions = 0
    for a in actions:
        hit = fast.step(a)
        assert hit == slow.step(a)
        collisions += hit
        assert fast.state == slow.state
        assert fast.position == slow.position == fast.state[:2]
        angles = bearings + fast.state.theta
        np.testing.assert_array_equal(fast.cast_rays(angles, 10.0), slow.cast_rays(angles, 10.0))
    return collisions


@pytest.mark.parametrize("name", SCENARIOS)
def test_analytic_kernels_match_the_numpy_reference(name):
    s = ap.load_scenario(name)
    fast, slow = AnalyticSimulator(s, kernels=True), AnalyticSimulator(s, kernels=False)
    assert fast.kernels and not slow.kernels
    assert _roll(fast, slow, s, 6000) > 500  # the rollout does test the collision rule


@pytest.mark.parametrize("name", SCENARIOS)
def test_direct_chipmunk_calls_match_the_pymunk_wrappers(name):
    s = ap.load_scenario(name)
    fast, slow = PymunkSimulator(s, compiled=False), PymunkSimulator(s, direct=False)
    assert _roll(fast, slow, s, 6000) > 500


@pytest.mark.parametrize("name", SCENARIOS)
def test_chipmunk_called_from_compiled_code_matches_the_direct_path(name):
    s = ap.load_scenario(name)
    fast, slow = PymunkSimulator(s, compiled=True), PymunkSimulator(s, compiled=False)
    assert fast.compiled and not slow.compiled
    assert _roll(fast, slow, s, 6000) > 500
    assert fast.body.position == slow.body.position  # Pymunk's body moved, not a copy


def test_the_compiled_calls_are_checked_once_before_they_are_used():
    from acquire_pymunk.backends.pymunk_backend import compiled_agrees

    assert compiled_agrees()  # this platform's convention is the kernels'
    assert PymunkSimulator(ap.load_scenario("two_rooms")).compiled
    assert not PymunkSimulator(ap.load_scenario("two_rooms"), direct=False).compiled


def test_a_pickled_pymunk_simulator_continues_on_the_direct_path():
    s = ap.load_scenario("two_rooms")
    sim = PymunkSimulator(s)
    _roll(sim, PymunkSimulator(s, direct=False), s, 300)
    copy = pickle.loads(pickle.dumps(sim))
    assert copy.state == sim.state and copy.compiled
    assert not np.array_equal(copy.pointers, sim.pointers)  # its own space's, bound again
    _roll(copy, sim, s, 2000, seed=1)


def test_a_pickled_env_steps_its_own_space():
    env = ap.ForagingEnv("two_rooms")
    env.reset(seed=0)
    for a in [6] * 50:
        env.step(a)
    copy = pickle.loads(pickle.dumps(env))
    assert copy.task.world.pointers is copy.sim.pointers
    for a in [6, 12, 0, 3] * 100:
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = copy.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2
