"""Macro Q-learning against updates computed by hand (paper eq. 1).

A tiny world: the observation is ``(x, y)`` with x ∈ {0, 1, 2} and y ∈ {0, 1}, one tiling per
variable (features x and 3 + y), two primitives, α = 0.5 (0.25 per weight), γ = 0.9. The agent's
choices are scripted (``force_choices``) so that every number below can be checked on paper; the
agent runs its one compiled step, as always.
"""

from __future__ import annotations

import numpy as np
import pytest

from acquire_pymunk import ConfigError, load_scenario
from acquire_pymunk.learning import (
    BandSubgoal,
    FeatureSpec,
    LearningConfig,
    MacroQAgent,
    TilingSpec,
)

NAMES = ("x", "y")
TINY = FeatureSpec(
    (TilingSpec("x", ("x",), (1,), memory=3), TilingSpec("y", ("y",), (1,), memory=2)),
    discrete={"x": 3, "y": 2},
)
GAMMA = 0.9


def ReachX(target: int, name: str = "x==2") -> BandSubgoal:
    """Subgoal: x == target (a band [target, target] of x, any room)."""
    return BandSubgoal(name, value_index=0, low=target, high=target)


def make_agent(subgoals=(), **cfg) -> MacroQAgent:
    # the paper's eq. 1 (SMDP updates, no interruption, no replay) unless a test says otherwise
    base = {"alpha": 0.5, "gamma": GAMMA, "macro_gamma": GAMMA, "epsilon": 0.0, "macro_alpha": 0.5, "initial_value": 0.0,
            "macro_values": "smdp", "interruption": False, "macro_replay": 0}  # fmt: skip
    config = LearningConfig(**{**base, **cfg})
    return MacroQAgent(
        load_scenario("two_rooms"),
        NAMES,
        2,
        config,
        list(subgoals),
        TINY,
        TINY,
        seed=0,
    )


def script(agent: MacroQAgent, columns: list[int]) -> None:
    """Make the agent's ε-greedy choices follow ``columns``."""
    agent.force_choices(columns)


def s(x, y):
    return np.array([float(x), float(y)])


def test_one_step_q_learning_by_hand():
    agent = make_agent()
    script(agent, [1, 1, 0])
    assert agent.start(s(0, 0)) == 1
    assert agent.step(1.0, s(1, 1)) == 1
    # Q(s0, 1) = 0 -> target 1 + 0.9 * 0: each of features 0 and 3 gains 0.25
    np.testing.assert_allclose(agent.q.w[:, 1], [0.25, 0, 0, 0.25, 0])
    assert agent.step(0.0, s(0, 0)) == 0
    # Q(s1, 1) = 0 -> target 0 + 0.9 * max Q(s0, .) = 0.9 * 0.5 = 0.45: features 1 and 4 gain 0.1125
    np.testing.assert_allclose(agent.q.w[:, 1], [0.25, 0.1125, 0, 0.25, 0.1125])
    np.testing.assert_allclose(agent.q.w[:, 0], 0.0)


def test_initial_value_is_spread_over_the_active_tilings():
    agent = make_agent(initial_value=2.0)
    np.testing.assert_allclose(agent.q.values(agent.coder.indices(s(1, 0))), [2.0, 2.0])
    agent.add_macro(ReachX(2))
    np.testing.assert_allclose(agent.q.values(agent.coder.indices(s(1, 0))), [2.0, 2.0, 2.0])
    assert np.all(agent.bank.w == 0.0)  # a macro's own values start at zero


def test_a_macro_spanning_three_steps_by_hand():
    agent = make_agent([ReachX(2)])
    agent.bank.w[0, :, 0] = 0.05  # the macro prefers primitive 0 everywhere: Q_m(s, 0) = 0.1
    script(agent, [2, 1])  # start the macro (column 2), then primitive 1 once it is over
    assert agent.start(s(0, 0)) == 0 and agent.running_macro == 0
    # step 1: r = 0, s1 = (1, 0); the macro's own value Q_m(s0, 0) = 0.1 -> 0.9 * 0.1 = 0.09
    assert agent.step(0.0, s(1, 0)) == 0
    assert agent.bank.w[0, 0, 0] == pytest.approx(0.05 - 0.25 * 0.01)
    # step 2: r = 1, s2 = (1, 1); primitive 0 in s1: 0 -> 1 (features 1, 3 gain 0.25)
    assert agent.step(1.0, s(1, 1)) == 0
    np.testing.assert_allclose(agent.q.w[:, 0], [0, 0.25, 0, 0.25, 0])
    # step 3: r = 0, s3 = (2, 1) reaches the subgoal; the macro ends
    assert agent.step(0.0, s(2, 1)) == 1
    assert agent.running_macro == -1
    # primitive 0 in s2 = (1, 1): Q = 0.25 + 0 -> target 0 + 0.9 * max Q(s3, .) = 0
    np.testing.assert_allclose(agent.q.w[:, 0], [0, 0.1875, 0, 0.25, -0.0625])
    # eq. 1: Q(s0, m) = 0 -> r1 + γ r2 + γ² r3 + γ³ max Q(s3, .) = 0 + 0.9 + 0 + 0 = 0.9
    np.testing.assert_allclose(agent.q.w[:, 2], [0.225, 0, 0, 0.225, 0])
    # the macro's own value of its last step: Q_m(s2, 0) = 0.048125 + 0.05 -> pseudo-reward 1
    assert agent.bank.w[0, 1, 0] == pytest.approx(0.048125 + 0.25 * (1 - 0.098125))
    assert agent.bank.w[0, 4, 0] == pytest.approx(0.05 + 0.25 * (1 - 0.098125))
    record = agent.macros[0]
    assert (record.executions, record.successes) == (1, 1)


def test_a_macro_that_times_out_bootstraps_with_gamma_to_the_n():
    agent = make_agent([ReachX(2)], macro_timeout=2, initial_value=0.0)
    agent.q.w[1, 1] = 0.5  # Q((1, y), 1) = 0.5: the value the macro's end bootstraps on
    agent.bank.w[0, :, 0] = 0.05
    script(agent, [2, 0])
    agent.start(s(0, 0))
    agent.step(1.0, s(1, 0))
    agent.step(1.0, s(1, 1))  # second step: timeout, subgoal not reached
    assert agent.running_macro == -1
    # R = 1 + 0.9 * 1 = 1.9; bootstrap 0.9² * max Q(s2, .) = 0.81 * 0.5 (primitive 1 at (1, 1))
    target = 1.9 + 0.81 * 0.5
    np.testing.assert_allclose(agent.q.w[[0, 3], 2], [0.25 * target] * 2)
    assert (agent.macros[0].executions, agent.macros[0].successes) == (1, 0)


def test_macros_learn_off_policy_from_primitive_steps():
    agent = make_agent([ReachX(2)])
    script(agent, [0, 0])
    agent.start(s(1, 0))
    agent.step(0.0, s(2, 0))  # a primitive reached the macro's subgoal
    # Q_m((1, 0), 0): 0 -> pseudo-reward 1 (terminal): features 1 and 3 gain 0.25
    np.testing.assert_allclose(agent.bank.w[0, :, 0], [0, 0.25, 0, 0.25, 0])


def test_a_macro_is_not_available_where_its_subgoal_holds():
    agent = make_agent([ReachX(2)], epsilon=1.0)
    agent.seed(np.random.SeedSequence(1))
    agent.start(s(2, 0))
    chosen = set()
    for _ in range(300):
        chosen.add(agent.step(0.0, s(2, 0)))
        assert agent.running_macro == -1  # never started in its own subgoal
    assert chosen == {0, 1}


def choices(q: np.ndarray, available: np.ndarray, epsilon: float, seed: int, n: int,
            **cfg) -> list[int]:  # fmt: skip
    """``n`` columns chosen by the compiled choice (``kernels.choice.choose_action``) for values
    ``q`` over 2 primitives and ``len(available)`` macros."""
    from acquire_pymunk.learning.kernels import records as R
    from acquire_pymunk.learning.kernels.choice import choose_action
    from acquire_pymunk.learning.rng import RandomStream

    agent = make_agent([ReachX(2)] * len(available), epsilon=epsilon, **cfg)
    agent.seed(np.random.SeedSequence(seed))
    agent._records()
    work, stats, state = agent._work, agent.bank.stats, agent._state
    settings = agent._settings
    rng = agent._rng
    assert isinstance(rng, RandomStream)
    n_m = len(available)
    qm = np.zeros((max(1, n_m), 2))
    picked = []
    for _ in range(n):
        state.ints[R.I_RUNNING] = state.ints[R.I_START] = state.ints[R.I_FORCE] = -1
        rng.reserve()
        a = choose_action(settings, state.ints, state.floats, rng.raw, rng.state, q, qm, work,
                          stats, available, 2, n_m, -1)  # fmt: skip
        started = state.ints[R.I_START]
        picked.append(2 + int(started) if started >= 0 else int(a))
    return picked


def test_epsilon_one_explores_primitives_and_macros_uniformly():
    picks = np.bincount(choices(np.zeros(3), np.array([True]), 1.0, 3, 3000), minlength=3)
    assert np.all(np.abs(picks / 3000 - 1 / 3) < 0.04)
    assert set(choices(np.zeros(3), np.array([False]), 1.0, 3, 300)) == {0, 1}  # not available


def test_exploration_over_the_primitives_never_starts_a_macro_at_random():
    one = np.array([True])
    picks = np.bincount(choices(np.zeros(3), one, 1.0, 3, 3000, exploration="primitives"),
                        minlength=3)  # fmt: skip
    assert picks[2] == 0 and np.all(np.abs(picks[:2] / 3000 - 1 / 2) < 0.04)
    # the greedy choice still starts it
    assert set(choices(np.array([0.0, 0.0, 1.0]), one, 0.0, 3, 50, exploration="primitives")) == {2}
    # the same draws as ε over every choice: where those picked a primitive, so does this
    every = choices(np.zeros(2), np.zeros(0, dtype=bool), 0.5, 4, 400)
    prim = choices(np.array([0.0, 0.0, -1.0]), one, 0.5, 4, 400, exploration="primitives")
    assert prim == every
    with pytest.raises(ConfigError, match="exploration"):
        LearningConfig(exploration="macros")


def test_greedy_ties_are_broken_at_random():
    none = np.zeros(0, dtype=bool)
    assert set(choices(np.array([1.0, 1.0]), none, 0.0, 5, 100)) == {0, 1}
    assert set(choices(np.array([1.0, 2.0]), none, 0.0, 5, 50)) == {1}


def test_a_forced_choice_draws_no_random_number():
    forced, free = make_agent(epsilon=1.0), make_agent(epsilon=1.0)
    forced.force_choices([1])
    assert forced.start(s(0, 0)) == 1
    free.start(s(0, 0))
    assert forced._rng.state[0] == 0 < free._rng.state[0]  # the read position in the stream


def test_removing_a_macro_drops_its_column():
    agent = make_agent([ReachX(2), ReachX(1, name="x==1")])
    agent.q.w[:, 3] = 7.0
    agent.remove_macro(0)
    assert agent.q.n_actions == 3 and np.all(agent.q.w[:, 2] == 7.0)
    assert [m.name for m in agent.macros] == ["x==1"]


def test_interruption_ends_a_macro_where_a_primitive_is_worth_more_by_hand():
    for margin, interrupted in ((0.0, True), (0.4, True), (0.6, False)):
        agent = make_agent([ReachX(2)], interruption=True, interruption_margin=margin)
        agent.q.w[1, 1] = 0.5  # Q((1, y), 1) = 0.5; the macro's main value is 0 everywhere
        script(agent, [2, 0])  # start the macro in (0, 0); after it ends, primitive 0
        agent.start(s(0, 0))
        agent.step(1.0, s(1, 0))  # in (1, 0): max Q = 0.5 against Q((1, 0), m) = 0
        assert (agent.running_macro == -1) is interrupted, margin
        if interrupted:
            # eq. 1 with n = 1: Q(s0, m) = 0 -> r + γ max Q(s1, .) = 1 + 0.9 * 0.5 = 1.45
            np.testing.assert_allclose(agent.q.w[[0, 3], 2], [0.25 * 1.45] * 2)
            assert (agent.macros[0].executions, agent.macros[0].successes) == (1, 0)
        else:
            assert np.all(agent.q.w[:, 2] == 0.0)


def test_the_new_options_are_validated():
    from acquire_pymunk import ConfigError

    for bad in ({"interruption": 1}, {"interruption_margin": -0.1}, {"macro_values": "td"}):
        with pytest.raises(ConfigError, match=next(iter(bad))):
            LearningConfig(**bad)


def test_intra_option_learning_by_hand():
    """Every step whose primitive is the macro's own greedy choice updates Q(s, m) towards
    r + γ U(s', m): U = max_b Q(s', b) where the subgoal holds in s' (it terminates), else
    Q(s', m) (Sutton, Precup & Singh 1998); the macro need not be running."""
    agent = make_agent([ReachX(2)], macro_values="intra_option")
    agent.bank.w[0, :, 0] = 0.05  # the macro's greedy choice is primitive 0 everywhere
    script(agent, [0])
    agent.start(s(1, 0))
    agent.step(1.0, s(2, 0))  # primitive 0 reaches the subgoal: U = max Q(s', .) = 0
    # Q((1, 0), m) = 0 -> 1 + 0.9 * 0: features 1 and 3 gain 0.25; the primitive likewise
    np.testing.assert_allclose(agent.q.w[:, 2], [0, 0.25, 0, 0.25, 0])
    np.testing.assert_allclose(agent.q.w[:, 0], [0, 0.25, 0, 0.25, 0])

    agent = make_agent([ReachX(2)], macro_values="intra_option")
    agent.bank.w[0, :, 0] = 0.05
    agent.q.w[1, 2] = 0.4  # Q((1, y), m) = 0.4
    script(agent, [0])
    agent.start(s(0, 0))
    agent.step(0.0, s(1, 0))  # not in the subgoal: U = Q(s', m) = 0.4
    # Q((0, 0), m) = 0 -> 0 + 0.9 * 0.4 = 0.36: features 0 and 3 gain 0.09
    np.testing.assert_allclose(agent.q.w[:, 2], [0.09, 0.4, 0, 0.09, 0])

    agent = make_agent([ReachX(2)], macro_values="intra_option")
    agent.bank.w[0, :, 0] = 0.05
    script(agent, [1])  # not the macro's choice: no update of its column
    agent.start(s(1, 0))
    agent.step(1.0, s(2, 0))
    assert np.all(agent.q.w[:, 2] == 0.0)


@pytest.mark.parametrize(("mode", "expected"), [("smdp", 0.1125), ("intra_option", 0.0)])
def test_which_updates_a_finished_macro_run_makes(mode, expected):
    agent = make_agent([ReachX(2)], macro_timeout=1, macro_values=mode)
    agent.q.w[1, 1] = 0.5  # max Q((1, y), .) = 0.5, Q((1, y), m) = 0
    agent.bank.w[0, :, 0] = 0.05
    script(agent, [2])
    agent.start(s(0, 0))
    agent.step(0.0, s(1, 0))  # the macro times out after one step
    assert agent.running_macro == -1
    # SMDP: 0 -> 0 + 0.9 * 0.5 = 0.45 (0.1125 per feature); intra-option: 0 -> 0.9 * Q(s', m) = 0
    np.testing.assert_allclose(agent.q.w[[0, 3], 2], [expected] * 2)


def test_a_lever_that_left_the_package_is_an_unknown_parameter():
    with pytest.raises(TypeError, match="new_macro_value"):
        LearningConfig(new_macro_value=0.0)


def test_the_macros_own_discount_is_macro_gamma():
    """The pseudo-reward task bootstraps with γ_m, the main values still with γ."""
    agent = make_agent([ReachX(2)], macro_gamma=0.5)
    agent.bank.w[0, :, 0] = 0.05  # Q_m(s, 0) = 0.1 everywhere
    script(agent, [1])
    assert agent.start(s(0, 0)) == 1
    agent.step(0.0, s(1, 0))
    # own value of primitive 1 in s0: 0 -> 0.5 · max Q_m(s1, ·) = 0.05; α_m/n = 0.25 per weight
    np.testing.assert_allclose(agent.bank.w[0, [0, 3], 1], [0.0125, 0.0125])
    # main value of primitive 1: 0 -> 0 + 0.9 · max Q(s1, ·) = 0 (all zero): unchanged
    np.testing.assert_allclose(agent.q.w[:, 1], 0.0)
    with pytest.raises(ConfigError, match="macro_gamma"):
        LearningConfig(macro_gamma=1.5)


@pytest.mark.parametrize(("replay", "weight"), [(0, 0.25), (1, 0.375)], ids=["none", "once"])
def test_replay_of_a_one_transition_memory_by_hand(replay, weight):
    """``macro_replay`` k: after its own update, each step replays k stored transitions. With a
    memory of one, that is the same transition again, from the values just updated."""
    agent = make_agent([ReachX(2)], macro_replay=replay, macro_replay_memory=1)
    script(agent, [1])
    agent.start(s(1, 0))
    agent.step(0.0, s(2, 0))
    # into the subgoal: target 1; first 0.25 · (1 − 0) per weight, then 0.25 · (1 − 0.5)
    np.testing.assert_allclose(agent.bank.w[0, [1, 3], 1], [weight] * 2, rtol=1e-12)
    np.testing.assert_allclose(agent.bank.w[0, :, 0], 0.0)


def test_replay_teaches_a_macro_created_later():
    """A replayed transition's subgoal tests are made at replay, in its stored ``s'``: a macro
    created after the transition still learns that it reached its subgoal there."""
    runs = {}
    for replay in (0, 16):
        agent = make_agent([ReachX(1, "x==1")], macro_replay=replay, macro_replay_memory=2)
        script(agent, [1, 0])
        agent.start(s(1, 0))
        agent.step(0.0, s(2, 0))  # (s = (1, 0), a = 1, s' = (2, 0)) is stored
        agent.add_macro(ReachX(2))
        agent.step(0.0, s(0, 1))
        runs[replay] = agent.bank.w[1].copy()
    # only the replay credits the new macro with reaching x == 2 by action 1 from (1, 0)
    np.testing.assert_allclose(runs[0][[1, 3], 1], 0.0)
    assert np.all(runs[16][[1, 3], 1] > 0.0)


def test_replay_settings_are_checked():
    for field, bad in (("macro_replay", -1), ("macro_replay", 17), ("macro_replay_memory", 0)):
        with pytest.raises(ConfigError, match=field):
            LearningConfig(**{field: bad})
