"""The compiled rules against NumPy expressions written here as references (the package has no
second implementation: the golden digests pin whole runs)."""

from __future__ import annotations

import numpy as np
import pytest

import acquire_pymunk as ap
from acquire_pymunk.learning import (
    ActionValues,
    BandSubgoal,
    MacroBank,
    TileCoder,
    macro_features,
    paper_features,
)
from acquire_pymunk.learning.kernels import clusters, tiles, values

TWO = ap.load_scenario("two_rooms")
NAMES = ap.ForagingEnv(TWO).observation_names


def _numpy_indices(coder: TileCoder, obs: np.ndarray) -> np.ndarray:
    """Tile coding as the module docstring of tiles.py states it, in NumPy."""
    x = np.append(obs, 0.0)[coder._gather]
    q = np.clip(np.floor((x - coder._low) * coder._scale + coder._offset), 0.0, coder._top)
    code = (q.astype(np.int64) * coder._stride).sum(axis=1)
    z = code.astype(np.uint64) ^ coder._salt
    z = (z ^ (z >> np.uint64(30))) * tiles.MIX_A
    z = (z ^ (z >> np.uint64(27))) * tiles.MIX_B
    z = z ^ (z >> np.uint64(31))
    hashed = (z % coder._memory).astype(np.int64)
    return np.where(coder._exact, code, hashed) + coder._base


def test_tile_indices_match_the_stated_coding():
    rng = np.random.default_rng(0)
    env = ap.ForagingEnv(TWO, backend="analytic")
    low, high = env.observation_space.low, env.observation_space.high
    for spec in (paper_features(TWO.sensors, 2), macro_features(TWO.sensors, 2)):
        coder = TileCoder(NAMES, spec)
        for _ in range(3000):
            obs = rng.uniform(low - 1, high + 1)  # also outside the ranges: clipping
            obs[NAMES.index("room")] = rng.integers(2)
            with np.errstate(over="ignore"):
                expected = _numpy_indices(coder, obs)
            np.testing.assert_array_equal(coder.indices(obs), expected)


def test_value_sums_are_numpys_to_the_bit():
    rng = np.random.default_rng(1)
    q = ActionValues(1000, 13, 10, 1.0, capacity=33)
    w = rng.standard_normal((1000, 33)) * 10.0 ** rng.integers(-8, 8, size=(1000, 33))
    q._w[:] = w
    q.touched[:] = 1
    for n in (13, 20, 33):
        q._n = n
        for _ in range(500):
            idx = rng.choice(1000, 10, replace=False)
            np.testing.assert_array_equal(q.values(idx), w[idx, :n].sum(axis=0))
            a = int(rng.integers(n))
            assert q.value(idx, a) == float(w[idx, a].sum())


def test_bank_values_and_learning_by_the_stated_rule():
    rng = np.random.default_rng(2)

    bank = MacroBank(500, 13, 2, capacity=6)
    for _ in range(5):
        bank.add(BandSubgoal("g", 0, 0.0, 1.0))
    bank._w[:] = rng.standard_normal(bank._w.shape)
    for _ in range(500):
        idx, idx2 = rng.choice(500, 2, replace=False), rng.choice(500, 2, replace=False)
        w = bank.w.copy()
        np.testing.assert_array_equal(bank.values(idx), w[:, idx, :].sum(axis=1))
        reached = rng.random(5) < 0.3
        a = int(rng.integers(13))
        nxt = bank.values(idx2)
        values.bank_learn(bank._rows, idx, bank.subgoal_codes[0], a, reached, nxt, 0.2, 0.99, 0, 5)
        target = np.where(reached, 1.0, 0.99 * nxt.max(axis=1))  # α/n: 0.2 over 2 tilings
        w[:, idx, a] += (0.1 * (target - w[:, idx, a].sum(axis=1)))[:, None]
        np.testing.assert_array_equal(bank.w, w)


def test_a_macro_of_a_by_entry_coding_reads_and_learns_only_its_entrys_tiling():
    rng = np.random.default_rng(3)
    # three tilings: over entries (0, 9), (1, 9) and (2, 9); macros on entries 1, 9 and 5
    bank = MacroBank(600, 4, 3, capacity=3, by_entry=((0, 9), (1, 9), (2, 9)))
    for entry in (1, 9, 5):
        bank.add(BandSubgoal("g", entry, 0.0, 1.0))
    assert [bank.tilings(g.code()) for g in bank.subgoals] == [(1, 2), (0, 3), (0, 3)]
    bank._w[:] = rng.standard_normal(bank._w.shape)
    idx, idx2 = np.array([7, 211, 402]), np.array([9, 250, 590])
    w = bank.w.copy()
    q = bank.values(idx)
    np.testing.assert_array_equal(q[0], w[0, 211])
    np.testing.assert_array_equal(q[1:], w[1:, idx, :].sum(axis=1))
    nxt = bank.values(idx2)
    reached = np.array([False, True, False])
    values.bank_learn(bank._rows, idx, bank.subgoal_codes[0], 2, reached, nxt, 0.3, 0.9, 0, 3)
    target = np.where(reached, 1.0, 0.9 * nxt.max(axis=1))
    w[0, 211, 2] += 0.3 * (target[0] - w[0, 211, 2])  # one tiling: the whole step
    for m in (1, 2):
        w[m, idx, 2] += 0.1 * (target[m] - w[m, idx, 2].sum())
    np.testing.assert_allclose(bank.w, w, rtol=0, atol=1e-15)


@pytest.mark.parametrize("dim", [3, 7, 8, 9, 16, 20])
def test_squared_distances_are_numpys_to_the_bit(dim):
    rng = np.random.default_rng(dim)
    centres = rng.standard_normal((500, dim)) * 10.0 ** rng.integers(-3, 3, (500, dim))
    x = rng.standard_normal(dim)
    out = [clusters.row_distance(centres, j, x) for j in range(400)]
    np.testing.assert_array_equal(out, np.square(centres[:400] - x).sum(axis=1))


def test_the_cluster_grid_finds_the_references_nearest_wherever_it_matters():
    """Searching only the neighbouring grid cells never changes the decision."""
    from acquire_pymunk.discovery import AdaptiveKMeans

    rng = np.random.default_rng(4)
    dims = np.array([7, 5, 0, 3])  # room, door distance and two sonars, as the agent's grid
    for threshold in (0.5, 5.0, 40.0):
        km = AdaptiveKMeans(dim=8, threshold=threshold, capacity=4096)
        inv_cell = 1.0 / (np.sqrt(threshold) * (1.0 + 1e-6))
        head = np.zeros(clusters.GRID_BUCKETS, dtype=np.int64)
        links = np.zeros((4096, 4), dtype=np.int64)
        q = np.zeros((2, 4), dtype=np.int64)
        for _ in range(3000):
            x = rng.uniform(0, 10, 8) // 0.5 * 0.5  # a lattice: many exact ties
            x[7] = 10.0 * rng.integers(2)
            clusters.grid_rebuild(km._centres, km.n, dims, inv_cell, head, links, q)
            j, d2 = km.nearest(x)
            gj, gd2 = clusters.grid_nearest(
                km._centres, x, dims, inv_cell, head, links, q, threshold
            )
            if d2 <= threshold:
                assert (gj, gd2) == (j, d2)
            else:
                assert gd2 > threshold
            km.observe(x)
        assert km.n > 10


def test_the_flat_boundary_takes_every_array_of_the_records_in_order():
    """step_flat/act_flat rebuild the records from their arrays: one parameter per field, in the
    order of the records the step takes, and the agent passes exactly that many arrays."""
    import inspect

    from acquire_pymunk.learning.kernels import boundary, records, step

    fields = [f"r{i}_{f}" for i, (_, rec) in enumerate(records.STEP_RECORDS) for f in rec._fields]
    pairs = ((boundary.step_flat, step.agent_step, 3), (boundary.act_flat, step.agent_act, 2))
    for flat, target, lead in pairs:
        params = list(inspect.signature(getattr(flat, "py_func", flat)).parameters)
        assert params[lead:] == fields
        wanted = list(inspect.signature(getattr(target, "py_func", target)).parameters)
        assert wanted[lead:] == [n for n, _ in records.STEP_RECORDS]
    agent = ap.PrimitiveQAgent(
        ap.load_scenario("two_rooms"), ap.ForagingEnv().observation_names, 13
    )
    assert len(agent._records()) == len(fields)


def test_a_bank_keeps_every_macro_s_values_of_a_feature_side_by_side_through_growth_and_removal():
    """``MacroBank._rows`` is ``(features, slots, primitives)``, C-contiguous (one row read per
    state for all macros); ``_w`` and ``w`` are its ``(slots, features, primitives)`` views, the
    layout agent files hold, and writing ``_w`` lays a file's weights out as rows again."""
    rng = np.random.default_rng(4)
    bank = MacroBank(50, 3, 1, capacity=2)
    names = "abcde"
    for k in range(5):  # grows from 2 slots to 4, then 8
        bank.add(BandSubgoal(names[k], 0, 0.0, 1.0))
        bank.w[k] = rng.standard_normal((50, 3))
    assert bank._rows.shape == (50, 8, 3) and bank._rows.flags.c_contiguous
    kept = bank.w.copy()
    for m in range(5):
        np.testing.assert_array_equal(bank._rows[:, m], kept[m])
    bank.remove(1)
    np.testing.assert_array_equal(bank.w, kept[[0, 2, 3, 4]])
    np.testing.assert_array_equal(bank.values(np.array([7])), kept[[0, 2, 3, 4], 7])
    saved = np.ascontiguousarray(bank._w)
    bank._w = saved
    assert bank._rows.flags.c_contiguous and bank._rows.shape == (50, 8, 3)
    np.testing.assert_array_equal(bank.w, kept[[0, 2, 3, 4]])
