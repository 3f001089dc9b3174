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
from acquire_pymunk.learning import LearningConfig, PrimitiveQAgent
from acquire_pymunk.learning.kernels import records as R
from acquire_pymunk.learning.run import run_agent
from tests.learning.test_macro_q import NAMES, TINY, ReachX, make_agent, s, script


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


def test_a_running_macro_s_primitives_are_traced_and_it_keeps_them_while_greedy():
    """With a macro: every primitive it takes is traced; its steps keep the traces while the
    macro holds the best value (though its primitive is not the best primitive), and a
    non-greedy primitive after it ends cuts them (the paper's eq. 1, no interruption)."""
    agent = make_agent([ReachX(2)], trace_decay=0.5)
    agent.bank.w[0, :, 0] = 0.05  # the macro takes primitive 0 everywhere
    agent.q.w[:, 2] = 0.5  # Q(s, m) = 1: the macro is the greedy choice wherever it may start
    agent.q.w[1, 1] = 0.2  # in x = 1 primitive 1 is the better primitive
    agent.q.w[2, 0] = 0.3  # in x = 2 primitive 0 is
    script(agent, [2, 1])
    agent.start(s(0, 0))
    # (s0, 0), features 0, 3: δ = 0.9 · Q(s1, m) = 0.9 → 0.225; in s1 the macro's primitive 0
    # (worth 0 < 0.2) runs on, but the macro is greedy: the trace decays to 0.45, not cut
    agent.step(0.0, s(1, 0))
    assert agent._state.ints[R.I_TRACE_N] == 1
    # (s1, 0), features 1, 3: δ = 1 + 0.9 · 1 − 0.225 = 1.675 → 0.41875; feature 3's trace is
    # replaced, feature 0's (0.45) gains 0.18843750
    agent.step(1.0, s(1, 1))
    np.testing.assert_allclose(agent.q.w[:, 0], [0.4134375, 0.41875, 0.3, 0.64375, 0])
    # the macro reaches x = 2 and ends; (s2, 0), features 1, 4: δ = 0.9 · 0.3 − 0.41875 =
    # −0.14875 → −0.0371875, feature 0 (trace 0.2025) and 3 (0.45) too; primitive 1 (worth 0 <
    # 0.3) is chosen next: every trace cut
    agent.step(0.0, s(2, 1))
    after = [0.4134375 - 0.0371875 * 0.2025, 0.41875 - 0.0371875, 0.3,
             0.64375 - 0.0371875 * 0.45, -0.0371875]  # fmt: skip
    np.testing.assert_allclose(agent.q.w[:, 0], after)
    assert agent._state.ints[R.I_TRACE_N] == 0
    # (s3, 1), features 2, 4: δ = 0.9 · Q(s4, 0) moves it alone; column 0 stays
    agent.step(0.0, s(2, 0))
    np.testing.assert_allclose(agent.q.w[:, 0], after)
    np.testing.assert_allclose(agent.q.w[[2, 4], 1], [0.25 * 0.9 * (0.3 + after[3])] * 2)


def test_a_choice_left_to_agent_act_decays_or_cuts_the_traces_as_the_step_s_own():
    """A step that waits for Python (acQuire's peaks) learns without choosing, then chooses in
    ``agent_act``: the same traces as the one-call step, greedy and exploratory choices alike."""
    whole, split = (make_agent([ReachX(2)], trace_decay=0.5) for _ in range(2))
    path = [(0.0, 1, 0), (1.0, 1, 1), (0.0, 2, 1), (0.0, 2, 0), (1.0, 1, 0), (0.0, 0, 1)]
    for agent in (whole, split):
        agent.q.w[:, 2], agent.q.w[1, 1], agent.q.w[2, 0] = 0.5, 0.2, 0.3
        agent.bank.w[0, :, 0] = 0.05
        script(agent, [2, 1, 0, 1, 0])
        agent.start(s(0, 0))
    live = []
    for r, x, y in path:
        whole.step(r, s(x, y))
        split._step(r, s(x, y), 0)
        split._act(s(x, y), 0)
        for k in ("trace_rows", "trace_e"):
            np.testing.assert_array_equal(getattr(split._work, k), getattr(whole._work, k))
        assert split._state.ints[R.I_TRACE_N] == whole._state.ints[R.I_TRACE_N]
        live.append(int(whole._state.ints[R.I_TRACE_N]))
    np.testing.assert_array_equal(split.q.w, whole.q.w)
    assert max(live) >= 2 and 0 in live[1:]  # traces lived over steps, and were cut


def test_an_acquire_kind_takes_traces():
    config = LearningConfig(trace_decay=0.9)
    kind = AgentKind("acquire-lambda-test", "acquire", learning=config)
    agent = kind.build(ForagingEnv("two_rooms"))
    assert agent._work.trace_e.shape == (config.trace_length,)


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


def test_an_acquire_learner_with_traces_saved_midway_continues_as_if_it_never_stopped(tmp_path):
    """acQuire on Q(λ) through peaks (the choices ``agent_act`` makes) and a save: the same
    rewards, weights and ring as one unbroken run."""
    import acquire_pymunk as ap

    kind = AgentKind("acquire-lambda-test", "acquire", learning=LearningConfig(trace_decay=0.9))
    n = 15_000
    env = ap.ForagingEnv("two_rooms", backend="analytic")
    agent = kind.build(env)
    whole = ap.run_agent(env, agent, 2 * n, 5)
    env2 = ap.ForagingEnv("two_rooms", backend="analytic")
    agent2 = kind.build(env2)
    first = ap.run_agent(env2, agent2, n, 5)
    ap.save_agent(agent2, tmp_path / "agent.npz")
    ap.save_env(env2, tmp_path / "env.npz")
    agent3, env3 = ap.load_agent(tmp_path / "agent.npz"), ap.load_env(tmp_path / "env.npz")
    second = ap.run_agent(env3, agent3, n, resume=True)
    np.testing.assert_array_equal(whole.rewards, np.concatenate([first.rewards, second.rewards]))
    assert whole.rewards.sum() > 0 and agent.config.trace_decay == 0.9
    for k in ("trace_rows", "trace_e"):
        np.testing.assert_array_equal(getattr(agent3._work, k), getattr(agent._work, k))
    np.testing.assert_array_equal(agent.q._w, agent3.q._w)
