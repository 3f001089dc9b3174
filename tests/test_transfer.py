"""Macros carried into a new world: their bands in every room, their policies code for code."""

from __future__ import annotations

import numpy as np
import pytest

import acquire_pymunk as ap
from acquire_pymunk import ConfigError
from acquire_pymunk.experiments import ExperimentConfig, run_experiment
from acquire_pymunk.experiments.registry import AGENT_KINDS
from acquire_pymunk.learning.subgoals import BandSubgoal
from acquire_pymunk.transfer import carry_macros


def _source_with_a_macro(room: int = 1):
    env = ap.ForagingEnv("two_rooms")
    source = AGENT_KINDS["acquire"].build(env)
    names = env.observation_names
    source.add_macro(BandSubgoal("approach-7", names.index("door_distance"), -np.inf, 2.0,
                                 names.index("room"), room, "room", cluster=7))  # fmt: skip
    source.bank._w[0] = np.random.default_rng(0).normal(size=source.bank._w[0].shape)
    return source


def test_a_carried_macro_acts_in_every_room_as_it_learnt_in_its_own():
    source = _source_with_a_macro(room=1)
    env = ap.ForagingEnv("four_rooms")
    target = AGENT_KINDS["acquire"].build(env)
    assert carry_macros(source, target) == 1
    sg = target.bank.subgoals[0]
    assert (sg.low, sg.high, sg.room_index, sg.initiation) == (-np.inf, 2.0, -1, "anywhere")
    assert target.macros[0].name == "carried-approach-7"
    rng = np.random.default_rng(1)
    low, high = env.observation_space.low, env.observation_space.high
    tgt_names = env.observation_names
    for _ in range(200):
        obs = rng.uniform(low, high)
        obs[tgt_names.index("room")] = rng.integers(4)
        src_obs = obs.copy()
        src_obs[tgt_names.index("room")] = 1  # the observation vectors share their layout
        i = target.macro_coder.indices(obs)[0]
        j = source.macro_coder.indices(src_obs)[0]
        np.testing.assert_array_equal(target.bank._w[0, i], source.bank._w[0, j])
    # the main values start afresh
    assert not target.q.touched.any()


def test_a_hashed_tiling_takes_the_mean_of_the_codes_it_folds(tmp_path):
    from acquire_pymunk.scenario.generator import n_room_scenario

    source = _source_with_a_macro()
    env = ap.ForagingEnv(n_room_scenario(9, layout="grid"))
    target = AGENT_KINDS["acquire"].build(env)
    assert not target.macro_coder.packed().tilings[0][0]  # hashed: 9 rooms do not fit
    carry_macros(source, target)
    w = target.bank._w[0]
    assert np.isfinite(w).all() and (w != 0).any()
    assert np.abs(w).max() <= np.abs(source.bank._w[0]).max()  # means never exceed the values


def test_cluster_subgoals_do_not_carry():
    env = ap.ForagingEnv("two_rooms")
    paper = AGENT_KINDS["acquire-paper"].build(env)
    from acquire_pymunk.discovery.subgoals import ClusterSubgoal

    paper.add_macro(ClusterSubgoal(3, "cluster-3", paper._current))
    with pytest.raises(ConfigError, match="only band subgoals"):
        carry_macros(paper, AGENT_KINDS["acquire"].build(ap.ForagingEnv("four_rooms")))


def test_an_experiment_starts_every_run_from_its_own_copy(tmp_path):
    source = tmp_path / "source"
    run_experiment(ExperimentConfig(agents=("acquire",), runs=2, steps=30_000, curve_stride=500),
                   source, save_agents=True)  # fmt: skip
    config = ExperimentConfig(scenario="four_rooms", agents=("acquire",), runs=2, steps=2_000,
                              curve_stride=500, init_from=str(source))  # fmt: skip
    out = tmp_path / "carried"
    results = run_experiment(config, out)
    assert sorted(p.name for p in (out / "init").iterdir()) == ["acquire-0.npz", "acquire-1.npz"]
    assert 'init_from = "init"' in (out / "config.toml").read_text()
    saved = [ap.load_agent(source / "agents" / f"acquire-{k}.npz") for k in range(2)]
    assert sum(len(a.macros) for a in saved) > 0  # there are macros to carry
    for r in results:
        carried = [n for n in r.macro_names if n.startswith("carried-")]
        assert len(carried) == len(saved[r.run].macros)
    run_experiment(config, out)  # the same experiment: resumed, nothing redone
    text = (out / "config.toml").read_text().replace('init_from = "init"', 'init_from = "/etc"')
    (out / "config.toml").write_text(text)
    with pytest.raises(ConfigError, match="trained agents are its init/"):
        ap.experiments.config_from_toml(out / "config.toml")
    missing = ExperimentConfig(scenario="four_rooms", agents=("acquire",), runs=3, steps=2_000,
                               curve_stride=500, init_from=str(source))  # fmt: skip
    with pytest.raises(ConfigError, match="no such file"):
        run_experiment(missing, tmp_path / "other")
