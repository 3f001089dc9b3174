"""Watkins's Q(λ) with replacing traces (``kernels.traces``) against updates computed by hand.

The tiny world of ``test_macro_q``: features x ∈ {0, 1, 2} (rows 0-2) and y ∈ {0, 1} (rows
3-4), two primitives, α = 0.5 (0.25 per weight), γ = 0.9, and λ = 0.5 (γλ = 0.45). Choices are
scripted; a scripted choice counts as greedy where its value is the best (Watkins's cut reads
the values, not how the choice was made).
"""

from __future__ import annotations

import numpy as np
import pytest

from acquire_pymunk import ConfigError, ForagingEnv, load_scenario
from acquire_pymunk.experiments.registry import AgentKind, agent_kind
from acquire_pymunk.learning import LearningConfig, MacroQAgent, PrimitiveQAgent
from acquire_pymunk.learning.kernels import records as R
from acquire_pymunk.learning.run import run_agent
from tests.learning.test_macro_q import NAMES, TINY, ReachX, s


def make(trace_decay: float = 0.5, **cfg) -> PrimitiveQAgent:
    config = LearningConfig(alpha=0.5, gamma=0.9, epsilon=0.0, initial_value=0.0,
                            trace_decay=trace_decay, **cfg)  # fmt: skip
    return PrimitiveQAgent(load_scenario("two_rooms"), NAMES, 2, config, TINY, seed=0)


def test_a_trace_carries_the_td_error_back_and_an_exploratory_choice_cuts_it():
    agent = make()
    agent.force_choices([1, 1, 0])
    agent.start(s(0, 0))
    agent.step(1.0, s(1, 1))  # δ = 1: features 0 and 3 of action 1 gain 0.25
    np.testing.assert_allclose(agent.q.w[:, 1], [0.25, 0, 0, 0.25, 0])
    # δ = 0.9 · Q(s0, 1) = 0.45 → 0.1125 for (s1, 1); (s0, 1)'s trace 0.45 → 0.050625
    agent.step(0.0, s(0, 0))
    np.testing.assert_allclose(agent.q.w[:, 1], [0.300625, 0.1125, 0, 0.300625, 0.1125])
    # action 0 in s0 is worth 0 < 0.5: exploratory, every trace cut; the next update moves
    # (s0, 0) only: δ = 0.9 · max Q((1, 0)) = 0.9 · 0.413125
    agent.step(0.0, s(1, 0))
    np.testing.assert_allclose(agent.q.w[:, 0], [0.092953125, 0, 0, 0.092953125, 0])
    np.testing.assert_allclose(agent.q.w[:, 1], [0.300625, 0.1125, 0, 0.300625, 0.1125])


def test_a_feature_seen_again_has_its_trace_replaced_not_accumulated():
    agent = make()
    agent.force_choices([0, 0, 0])
    agent.start(s(0, 0))
    agent.step(1.0, s(1, 0))  # features 0, 3 gain 0.25
    # (s, a) = ((1, 0), 0), features 1, 3: δ = 1 + 0.9 · 0.25 − 0.25 = 0.975 → 0.24375; feature
    # 3's trace is replaced by 1 (not 1.45), feature 0's decayed to 0.45 → 0.1096875
    agent.step(1.0, s(0, 1))
    np.testing.assert_allclose(agent.q.w[:, 0], [0.3596875, 0.24375, 0, 0.49375, 0])
    # ((0, 1), 0), features 0, 4: δ = −0.3596875 → −0.089921875; features 1, 3 trace 0.45 →
    # −0.04046484375; feature 0's old trace (0.2025) was replaced by this step's 1
    agent.step(0.0, s(2, 1))
    np.testing.assert_allclose(
        agent.q.w[:, 0],
        [0.269765625, 0.20328515625, 0, 0.45328515625, -0.089921875],
    )


def test_without_traces_the_step_is_one_step_q_learning():
    one, traced = make(0.0), make(1e-9)  # λ → 0: the same numbers, through the traces' code
    for agent in (one, traced):
        agent.force_choices([1, 0, 1, 0])
        agent.start(s(0, 0))
        for r, x, y in [(1.0, 1, 1), (0.0, 0, 0), (1.0, 2, 0), (0.0, 1, 1)]:
            agent.step(r, s(x, y))
    np.testing.assert_allclose(traced.q.w, one.q.w, rtol=0, atol=1e-9)
    assert one._work.trace_e.shape == (1,) and traced._work.trace_e.shape == (1,)


def test_trace_length_follows_gamma_lambda_and_is_checked():
    cfg = LearningConfig(gamma=0.9, trace_decay=0.5)
    assert cfg.trace_length == 9  # 0.45**9 < 1e-3 <= 0.45**8
    assert LearningConfig().trace_length == 1
    with pytest.raises(ConfigError, match="trace_decay"):
        LearningConfig(trace_decay=1.0)
    with pytest.raises(ConfigError, match="at most 10,000"):
        LearningConfig(gamma=1.0, trace_decay=0.9999)


def test_a_learner_with_macros_refuses_traces():
    config = LearningConfig(trace_decay=0.9)
    with pytest.raises(ConfigError, match="trace_decay"):
        MacroQAgent(load_scenario("two_rooms"), NAMES, 2, config, [ReachX(2)], TINY, TINY)
    with pytest.raises(ConfigError, match=r"learning\.trace_decay"):
        AgentKind("acquire-lambda", "acquire", learning=config)


def test_a_run_keeps_traces_and_a_loaded_agent_holds_the_same_ring(tmp_path):
    """(That it then continues exactly is ``test_saving``'s, for every kind.)"""
    from acquire_pymunk.saving import load_agent, save_agent

    env = ForagingEnv("two_rooms")
    agent = agent_kind("primitive-lambda").build(env)
    run_agent(env, agent, 3000, seed=3)
    assert agent._work.trace_e.shape == (agent.config.trace_length,)
    assert 0 < agent._state.ints[R.I_TRACE_N] <= agent.config.trace_length
    again = load_agent(save_agent(agent, tmp_path / "a.npz"))
    for k in ("trace_rows", "trace_e"):
        np.testing.assert_array_equal(getattr(again._work, k), getattr(agent._work, k))
