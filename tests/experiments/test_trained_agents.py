"""An experiment's trained agents: kept beside the runs, checked on resume, evaluated, watched."""

from __future__ import annotations

import csv
import logging
import shutil

import numpy as np
import pytest
from PIL import Image

import acquire_pymunk as ap
from acquire_pymunk import ConfigError
from acquire_pymunk.cli import main
from acquire_pymunk.experiments import ExperimentConfig, run_experiment
from acquire_pymunk.experiments.evaluate import SCRIPTED, evaluate_folder, read_evaluation

CONFIG = ExperimentConfig(agents=("acquire", "primitive"), runs=2, steps=4_000, curve_stride=500)


@pytest.fixture(scope="module")
def _trained_once(tmp_path_factory):
    out = tmp_path_factory.mktemp("trained") / "exp"
    run_experiment(CONFIG, out, save_agents=True)
    return out


@pytest.fixture
def trained(_trained_once, tmp_path):
    """A copy of one trained folder per test (tests edit it)."""
    out = tmp_path / "exp"
    shutil.copytree(_trained_once, out)
    return out


def test_every_run_keeps_its_agent_and_resume_redoes_a_run_without_one(trained, caplog):
    files = sorted(p.name for p in (trained / "agents").glob("*.npz"))
    assert files == ["acquire-0.npz", "acquire-1.npz", "primitive-0.npz", "primitive-1.npz"]
    header = ap.saving.agent_header(trained / "agents" / "acquire-1.npz")
    assert header["meta"]["run"] == "acquire-1" and header["meta"]["steps"] == 4_000
    agent = ap.load_agent(trained / "agents" / "acquire-1.npz")
    assert agent.t == 4_000
    (trained / "agents" / "primitive-0.npz").unlink()
    (trained / "agents" / "acquire-0.npz").write_bytes(b"PK\x03\x04 damaged")
    before = (trained / "runs" / "primitive-1.npz").stat().st_mtime_ns
    with caplog.at_level(logging.WARNING, logger="acquire_pymunk"):
        run_experiment(CONFIG, trained, save_agents=True)
    assert "damaged agent file" in caplog.text
    assert (trained / "agents" / "corrupt" / "acquire-0.npz").exists()
    assert (trained / "agents" / "primitive-0.npz").exists()
    assert (trained / "agents" / "acquire-0.npz").exists()
    assert (trained / "runs" / "primitive-1.npz").stat().st_mtime_ns == before  # not redone


def test_an_agent_file_of_another_experiment_is_refused(trained):
    path = trained / "agents" / "acquire-1.npz"
    path.rename(trained / "agents" / "acquire-7.npz")  # run 7 is outside the 2 runs
    with pytest.raises(ConfigError, match="does not belong to this experiment"):
        run_experiment(CONFIG, trained, save_agents=True)


def test_evaluation_runs_every_agent_greedily_beside_the_ceiling(trained):
    rows = evaluate_folder(trained, steps=3_000, epsilon=0.05)
    agents = sorted({r.agent for r in rows})
    assert agents == ["acquire", "primitive", SCRIPTED]
    assert all(r.steps == 3_000 for r in rows)
    ceiling = [r for r in rows if r.agent == SCRIPTED]
    assert all(r.food_per_10k > 100 for r in ceiling)  # the scripted forager eats
    with (trained / "evaluation.csv").open() as f:
        assert len(list(csv.DictReader(f))) == len(rows)
    # learning was off: the saved agents did not change
    saved = ap.load_agent(trained / "agents" / "primitive-0.npz")
    assert saved.t == 4_000
    assert main(["plot", str(trained)]) == 0
    assert "## Evaluation of the trained agents" in (trained / "report.md").read_text()


def test_an_evaluation_may_keep_learning_and_older_tables_read_as_learning_off(trained):
    assert main(["evaluate", str(trained), "--steps", "2000", "--learning", "--workers", "1"]) == 0
    rows = read_evaluation(trained)
    assert {r.learning for r in rows if r.agent != SCRIPTED} == {True}
    assert "with learning on (ε = 0.01)" in (trained / "report.md").read_text()
    path = trained / "evaluation.csv"
    lines = path.read_text().splitlines()
    drop = lines[0].split(",").index("learning")
    path.write_text("\n".join(",".join(c for i, c in enumerate(line.split(",")) if i != drop)
                              for line in lines) + "\n")  # fmt: skip
    assert {r.learning for r in read_evaluation(trained)} == {False}


def test_a_frozen_agent_learns_nothing(trained):
    agent = ap.load_agent(trained / "agents" / "acquire-0.npz")
    w, bank, n = agent.q._w.copy(), agent.bank._w.copy(), agent.kmeans.n
    finished = len(agent.trajectories.finished)
    agent.learning = False
    env = ap.ForagingEnv("two_rooms")
    ap.run_agent(env, agent, 3_000, 9)
    touched = agent.q.touched
    np.testing.assert_array_equal(agent.q._w[touched & (w != 0).any(axis=1)],
                                  w[touched & (w != 0).any(axis=1)])  # fmt: skip
    np.testing.assert_array_equal(agent.bank._w, bank)
    assert agent.kmeans.n == n and len(agent.trajectories.finished) == finished


@pytest.mark.parametrize("suffix", [".png", ".gif"])
def test_watching_a_saved_agent_draws_it(trained, tmp_path, suffix, capsys):
    out = tmp_path / f"watch{suffix}"
    assert main(["watch", str(trained), "--run", "acquire-1", "-o", str(out),
                 "--steps", "80"]) == 0  # fmt: skip
    with Image.open(out) as im:
        assert im.size[0] > 200
        if suffix == ".gif":
            assert im.n_frames == 81  # the start, then a frame a step (up to 200)
    assert main(["watch", str(trained), "--run", "acquire-9", "-o", str(out)]) != 0
    assert "must be one of the saved agents" in capsys.readouterr().err
