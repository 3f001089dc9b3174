"""The compiled kernels give bit-identical results to the NumPy reference path."""

from __future__ import annotations

import numpy as np
import pytest

import acquire_pymunk as ap
from acquire_pymunk.discovery import AcquireMacrosAgent, DiscoveryConfig
from acquire_pymunk.learning import (
    ActionValues,
    MacroBank,
    TileCoder,
    _kernels,
    macro_features,
    paper_features,
)

pytestmark = pytest.mark.skipif(not _kernels.AVAILABLE, reason="numba is not installed")

TWO = ap.load_scenario("two_rooms")
NAMES = ap.ForagingEnv(TWO).observation_names


def test_tile_indices_match_numpy():
    rng = np.random.default_rng(0)
    env = ap.ForagingEnv(TWO, backend="analytic")
    low, high = env.observation_space.low, env.observation_space.high
    for spec in (
        paper_features(TWO.sensors, 2),
        macro_features(TWO.sensors, 2),
    ):
        fast, slow = TileCoder(NAMES, spec, kernels=True), TileCoder(NAMES, spec, kernels=False)
        assert fast.kernels and not slow.kernels
        for _ in range(3000):
            obs = rng.uniform(low - 1, high + 1)  # also outside the ranges: clipping
            obs[NAMES.index("room")] = rng.integers(2)
            np.testing.assert_array_equal(fast.indices(obs), slow.indices(obs))


def test_value_sums_match_numpy():
    rng = np.random.default_rng(1)
    fast = ActionValues(1000, 13, 10, 1.0, capacity=33, kernels=True)
    slow = ActionValues(1000, 13, 10, 1.0, capacity=33, kernels=False)
    w = rng.standard_normal((1000, 33)) * 10.0 ** rng.integers(-8, 8, size=(1000, 33))
    fast._w[:] = w
    slow._w[:] = w
    for n in (13, 20, 33):
        fast._n = slow._n = n
        for _ in range(500):
            idx = rng.choice(1000, 10, replace=False)
            np.testing.assert_array_equal(fast.values(idx), slow.values(idx))


def test_bank_values_and_learning_match_numpy():
    rng = np.random.default_rng(2)

    class Goal:
        name = "g"

    fast, slow = (MacroBank(500, 13, 2, capacity=6, kernels=k) for k in (True, False))
    for bank in (fast, slow):
        for _ in range(5):
            bank.add(Goal())
    w = rng.standard_normal(fast._w.shape)
    fast._w[:] = w
    slow._w[:] = w
    for _ in range(500):
        idx, idx2 = rng.choice(500, 2, replace=False), rng.choice(500, 2, replace=False)
        np.testing.assert_array_equal(fast.values(idx), slow.values(idx))
        reached = rng.random(5) < 0.3
        a = int(rng.integers(13))
        fast.learn(idx, a, reached, fast.values(idx2), 0.1, 0.99)
        slow.learn(idx, a, reached, slow.values(idx2), 0.1, 0.99)
        np.testing.assert_array_equal(fast.w, slow.w)


def test_a_learning_run_is_bit_identical_on_both_paths():
    """The optimised path reproduces the reference path's learning curve and weights exactly."""

    def run(kernels: bool):
        env = ap.ForagingEnv(TWO, backend="analytic")
        discovery = DiscoveryConfig(k=3, min_support=0.6)  # macros early: the bank is exercised
        agent = AcquireMacrosAgent(
            env.scenario, env.observation_names, 13, discovery=discovery, kernels=kernels
        )
        rec = ap.run_agent(env, agent, 30_000, seed=3)
        return rec, agent

    (fast, fa), (slow, sa) = run(True), run(False)
    assert len(fast.macros) == 20 and (fast.running_macro >= 0).sum() > 10_000
    np.testing.assert_array_equal(fast.rewards, slow.rewards)
    np.testing.assert_array_equal(fast.running_macro, slow.running_macro)
    assert [m.name for m in fast.macros] == [m.name for m in slow.macros]
    np.testing.assert_array_equal(fa.q.w, sa.q.w)
    np.testing.assert_array_equal(fa.bank.w, sa.bank.w)


def _agent(kind: str, env, kernels: bool):
    s, names = env.scenario, env.observation_names
    if kind == "primitive":
        return ap.PrimitiveQAgent(s, names, 13, kernels=kernels)
    if kind == "doorway":
        return ap.DoorwayMacroAgent(s, names, 13, kernels=kernels)
    if kind == "doorway-on-policy":
        cfg = ap.LearningConfig(macro_off_policy=False, epsilon=0.3)
        return ap.DoorwayMacroAgent(s, names, 13, cfg, kernels=kernels)
    auto = DiscoveryConfig(k=3, min_support=0.6, filter="auto", min_excess_support=0.0,
                           prune_every=1000, prune_age=3000, prune_min_executions=1,
                           prune_min_success=0.9)  # fmt: skip
    return AcquireMacrosAgent(s, names, 13, discovery=auto, kernels=kernels)


@pytest.mark.parametrize("kind", ["primitive", "doorway", "doorway-on-policy", "acquire-auto"])
def test_every_agent_learns_bit_identically_on_both_paths(kind):
    """Fused compiled step and Python reference: same choices, weights, macros and records."""
    runs = []
    for kernels in (True, False):
        env = ap.ForagingEnv(TWO, backend="analytic")
        agent = _agent(kind, env, kernels)
        assert agent.fused is kernels
        runs.append((ap.run_agent(env, agent, 12_000, seed=5), agent))
    (fast, fa), (slow, sa) = runs
    np.testing.assert_array_equal(fast.rewards, slow.rewards)
    np.testing.assert_array_equal(fast.running_macro, slow.running_macro)
    np.testing.assert_array_equal(fa.q.w, sa.q.w)
    np.testing.assert_array_equal(fa.bank.w, sa.bank.w)
    assert [(m.name, m.executions, m.successes) for m in fast.macros] == [
        (m.name, m.executions, m.successes) for m in slow.macros
    ]
    if kind == "acquire-auto":
        assert fa.dropped and [m.name for m in fa.dropped] == [m.name for m in sa.dropped]
        np.testing.assert_array_equal(fa.kmeans.centres, sa.kmeans.centres)
        np.testing.assert_array_equal(fa._stats, sa._stats)
    if kind != "primitive":
        assert (fast.running_macro >= 0).sum() > 500  # the macro code paths did run


@pytest.mark.parametrize("dim", [3, 7, 8, 9, 16, 20])
def test_squared_distances_are_numpys_to_the_bit(dim):
    rng = np.random.default_rng(dim)
    centres = rng.standard_normal((500, dim)) * 10.0 ** rng.integers(-3, 3, (500, dim))
    x = rng.standard_normal(dim)
    out = _kernels.squared_distances(centres, 400, x, np.zeros(500))
    np.testing.assert_array_equal(out[:400], np.square(centres[:400] - x).sum(axis=1))


def test_the_cluster_grid_finds_the_references_nearest_wherever_it_matters():
    """Searching only the neighbouring grid cells never changes the decision."""
    from acquire_pymunk.discovery import AdaptiveKMeans

    rng = np.random.default_rng(4)
    dims = np.array([7, 5, 0, 3])  # room, door distance and two sonars, as the agent's grid
    for threshold in (0.5, 5.0, 40.0):
        km = AdaptiveKMeans(dim=8, threshold=threshold, capacity=4096)
        inv_cell = 1.0 / (np.sqrt(threshold) * (1.0 + 1e-6))
        head = np.zeros(_kernels.GRID_BUCKETS, dtype=np.int64)
        links = np.zeros((3, 4096), dtype=np.int64)
        q = np.zeros((2, 4), dtype=np.int64)
        for _ in range(3000):
            x = rng.uniform(0, 10, 8) // 0.5 * 0.5  # a lattice: many exact ties
            x[7] = 10.0 * rng.integers(2)
            _kernels.grid_rebuild(km._centres, km.n, dims, inv_cell, head, links, q)
            j, d2 = km.nearest(x)
            gj, gd2 = _kernels.grid_nearest(km._centres, x, dims, inv_cell, head, links, q)
            if d2 <= threshold:
                assert (gj, gd2) == (j, d2)
            else:
                assert gd2 > threshold
            km.observe(x)
        assert km.n > 10
