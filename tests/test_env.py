"""ForagingEnv: Gymnasium conventions, registration, determinism, backend agreement, rendering."""

from __future__ import annotations

import math
import pickle
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import acquire_pymunk as ap
from acquire_pymunk import ENV_ID, ConfigError, ForagingEnv


def test_check_env_passes(backend, scenario_name):
    env = ForagingEnv(scenario_name, backend=backend)
    check_env(env, skip_render_check=True)


def test_check_env_with_rendering():
    check_env(gym.make(ENV_ID, render_mode="rgb_array").unwrapped)


def test_registered_on_import_without_a_time_limit():
    spec = gym.spec(ENV_ID)
    assert spec.max_episode_steps is None
    env = gym.make(ENV_ID, scenario="four_rooms", backend="analytic")
    assert env.unwrapped.scenario.name == "four_rooms"
    assert env.unwrapped.backend == "analytic"
    env.reset(seed=0)
    for _ in range(50):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert not terminated and not truncated


def test_spaces():
    env = ForagingEnv()
    assert env.action_space == gym.spaces.Discrete(13)
    assert env.observation_space.shape == (22,)
    assert env.observation_space.dtype == np.float64
    assert len(env.observation_names) == 22


def test_info_holds_state_food_room_collided_ate_phase():
    env = ForagingEnv()
    _, info = env.reset(seed=0)
    assert set(info) == {"state", "food", "room", "collided", "ate", "phase"}
    assert info["state"] == {"x": 5.0, "y": 1.0, "theta": math.pi / 2, "v": 0.0, "omega": 0.0}
    assert info["food"] == (5.0, 5.0) and info["room"] == 0 and info["phase"] == 0
    env.reset(options={"state": {"x": 5.0, "y": 0.6, "theta": 3 * math.pi / 2, "v": 0.5}})
    _, _, _, _, info = env.step(0)
    assert info["collided"] is True and info["ate"] is False


def test_same_seed_same_observations(backend):
    a, b = ForagingEnv("four_rooms", backend=backend), ForagingEnv("four_rooms", backend=backend)
    oa, _ = a.reset(seed=42)
    ob, _ = b.reset(seed=42)
    np.testing.assert_array_equal(oa, ob)
    actions = np.random.default_rng(0).integers(0, 13, size=2000)
    for act in actions:
        oa, ra, *_ = a.step(act)
        ob, rb, *_ = b.step(act)
        assert ra == rb
        np.testing.assert_array_equal(oa, ob)


def test_backends_give_the_same_observations(scenario_name):
    a = ForagingEnv(scenario_name, backend="analytic")
    p = ForagingEnv(scenario_name, backend="pymunk")
    oa, _ = a.reset(seed=3)
    op, _ = p.reset(seed=3)
    rng = np.random.default_rng(3)
    probs = np.array([1] * 4 + [3] * 3 + [1] * 6) / 19
    eaten = 0
    for act in rng.choice(13, size=4000, p=probs):
        oa, ra, _, _, ia = a.step(act)
        op, rp, _, _, ip = p.step(act)
        np.testing.assert_allclose(oa, op, rtol=0, atol=1e-9)
        assert ra == rp and ia["collided"] == ip["collided"] and ia["state"] == ip["state"]
        eaten += ra
    assert eaten >= 0  # reached both rooms' food or not, the streams stayed identical


def test_reset_options_place_robot_and_food():
    env = ForagingEnv()
    _, info = env.reset(
        options={
            "state": {"x": 15.0, "y": 5.0, "theta": 1.0, "v": 0.2, "omega": 0.1},
            "food": [3, 4],
        }
    )
    assert info["state"] == {"x": 15.0, "y": 5.0, "theta": 1.0, "v": 0.2, "omega": 0.1}
    assert info["food"] == (3.0, 4.0) and info["room"] == 1


@pytest.mark.parametrize(
    "options,field",
    [
        ({"state": {"x": 5.0, "y": 0.2}}, "state"),  # inside the bottom wall
        ({"state": {"x": 10.0, "y": 2.0}}, "state"),  # inside the wall below the door
        ({"state": {"y": 5.0}}, "options.state.x"),
        ({"state": {"x": 5.0, "y": 5.0, "z": 1.0}}, "options.state.z"),
        ({"state": {"x": "a", "y": 5.0}}, "options.state.x"),
        ({"food": [40.0, 5.0]}, "food"),
        ({"food": [1.0]}, "options.food"),
        ({"wind": 3}, "options.wind"),
    ],
)
def test_bad_reset_options_are_clear_errors(options, field):
    with pytest.raises(ConfigError) as err:
        ForagingEnv().reset(options=options)
    assert err.value.field == field


def test_bad_actions_are_rejected():
    env = ForagingEnv()
    env.reset(seed=0)
    for bad in (13, -1, 2.5):
        with pytest.raises(ConfigError, match="action"):
            env.step(bad)


def test_pickle_round_trip_continues_identically(backend):
    env = ForagingEnv(backend=backend)
    env.reset(seed=5)
    for a in range(30):
        env.step(a % 13)
    clone = pickle.loads(pickle.dumps(env))
    for a in [6, 6, 6, 11, 11, 0, 3]:
        oa, *_ = env.step(a)
        ob, *_ = clone.step(a)
        np.testing.assert_array_equal(oa, ob)


def test_rgb_array_render():
    env = ForagingEnv("four_rooms", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 5  # not a blank image
    env.step(6)
    env.step(6)
    assert env.render().shape == frame.shape


def test_render_without_mode_warns_and_bad_mode_fails():
    env = ForagingEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None
    with pytest.raises(ConfigError, match="render_mode"):
        ForagingEnv(render_mode="human")


def test_stepping_does_not_import_matplotlib():
    code = (
        "import sys, acquire_pymunk as ap\n"
        "env = ap.ForagingEnv()\nenv.reset(seed=0)\n"
        "for _ in range(100): env.step(5)\n"
        "assert 'matplotlib' not in sys.modules, 'matplotlib imported on the step path'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("backend", ["analytic", "pymunk"])
def test_advance_is_step_without_the_copy_and_info(backend):
    fast, slow = ap.ForagingEnv(backend=backend), ap.ForagingEnv(backend=backend)
    fast.reset(seed=3)
    slow.reset(seed=3)
    actions = np.random.default_rng(3).integers(13, size=3000).tolist()
    for a in actions:
        obs, reward = fast.advance(a)
        obs2, reward2, *_, info = slow.step(a)
        np.testing.assert_array_equal(obs, obs2)
        assert reward == reward2
        assert fast.position() == (info["state"]["x"], info["state"]["y"])
