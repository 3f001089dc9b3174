"""Macros whose policy is the fixed door controller (``macro_policy = "door_controller"``).

The controller is the scripted forager's steering towards the doorway (one compiled function,
``_kernels.steer``); a running macro takes its action, and intra-option learning credits a
macro on the steps where that action was taken.
"""

from __future__ import annotations

import numpy as np
import pytest

import acquire_pymunk as ap
from acquire_pymunk import ConfigError, ForagingEnv, LearningConfig

N_PRIMITIVES = 13


def doorway_agent(env: ForagingEnv, **cfg) -> ap.DoorwayMacroAgent:
    config = LearningConfig(macro_policy="door_controller", **cfg)
    return ap.DoorwayMacroAgent(env.scenario, env.observation_names, N_PRIMITIVES, config, seed=1)


def steer_to_door(env: ForagingEnv, obs: np.ndarray) -> int:
    """The scripted forager's action with the food hidden: it then steers to the doorway."""
    hidden = obs.copy()
    hidden[env.observation_names.index("food_visible")] = 0.0
    return ap.ScriptedForager(env.observation_names).step(0.0, hidden)


def test_a_running_macro_takes_the_door_controllers_action():
    env = ForagingEnv("two_rooms")
    agent = doorway_agent(env, epsilon=0.3)
    obs, _ = env.reset(seed=0)
    action = agent.start(obs)
    checked = 0
    for _ in range(3000):
        obs, reward, *_ = env.step(action)
        action = agent.step(float(reward), obs)
        if agent.running_macro >= 0:
            assert action == steer_to_door(env, obs)
            checked += 1
    assert checked > 200  # the macros ran: the check above was made often
    executions = sum(m.executions for m in agent.macros)
    successes = sum(m.successes for m in agent.macros)
    assert executions > 0 and successes > 0


@pytest.mark.parametrize("follows", [True, False], ids=["controller's-action", "another-action"])
def test_intra_option_credit_follows_the_controller_by_hand(follows):
    """Q(s, m) starts at 1 (``initial_value``) everywhere; one step with reward 0 that the
    controller would have taken moves it by α (0 + γ Q(s', m) − Q(s, m)) = 0.05 × (0.99 − 1);
    any other action leaves it alone. The macro of the other room could not start in s."""
    env = ForagingEnv("two_rooms")
    agent = doorway_agent(env, epsilon=0.0, interruption=False)
    obs, _ = env.reset(seed=0)
    controller = steer_to_door(env, obs)
    a = controller if follows else (controller + 1) % N_PRIMITIVES
    agent.force_choices([a])
    assert agent.start(obs) == a
    s_features = agent.coder.indices(obs)
    obs2, reward, *_ = env.step(a)
    assert reward == 0.0
    agent.step(0.0, obs2)
    q_s = agent.q.values(s_features)
    expected = 1.0 + 0.05 * (0.99 * 1.0 - 1.0) if follows else 1.0
    np.testing.assert_allclose(q_s[N_PRIMITIVES], expected, rtol=0, atol=1e-12)  # room A's macro
    np.testing.assert_allclose(q_s[N_PRIMITIVES + 1], 1.0, rtol=0, atol=1e-12)  # room B's


def test_the_learned_policy_is_the_default_and_a_bad_policy_is_named():
    assert LearningConfig().macro_policy == "learned"
    with pytest.raises(ConfigError, match="macro_policy"):
        LearningConfig(macro_policy="scripted")


def test_the_door_controller_refuses_other_dynamics():
    """Its action table and speed forecast are the paper's: another world's dynamics is a
    clear error, not a controller that silently steers wrong."""
    from dataclasses import replace

    from acquire_pymunk.dynamics import DynamicsParams

    env = ForagingEnv("two_rooms")
    slippery = replace(env.scenario, dynamics=DynamicsParams(friction=0.2))
    config = LearningConfig(macro_policy="door_controller")
    with pytest.raises(ConfigError, match=r"macro_policy.*paper's dynamics"):
        ap.DoorwayMacroAgent(slippery, env.observation_names, N_PRIMITIVES, config)
    ap.DoorwayMacroAgent(slippery, env.observation_names, N_PRIMITIVES)  # learnt policies: fine
