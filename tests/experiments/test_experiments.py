"""Experiments: config and overrides, resumable results, SIGKILL recovery, Dask, any world."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from acquire_pymunk import ConfigError
from acquire_pymunk.cli import main
from acquire_pymunk.experiments import (
    ExperimentConfig,
    LocalExecutor,
    config_from_toml,
    config_to_toml,
    load_results,
    load_run,
    preset,
    run_experiment,
    run_seed,
    with_overrides,
)
from acquire_pymunk.experiments.report import write_report

TINY = ["--runs", "2", "--steps", "4000", "--curve-stride", "500", "--workers", "1"]


def test_presets():
    quick, paper = preset("quick"), preset("paper")
    assert (paper.runs, paper.steps) == (30, 1_000_000)
    assert paper.names == ("acquire-paper", "primitive", "doorway-paper", "scripted")
    assert paper.agent("acquire-paper").learning.alpha == 0.05
    assert quick.runs * quick.steps < paper.runs * paper.steps / 40
    with pytest.raises(ConfigError, match="preset"):
        preset("huge")


def test_the_improved_preset_runs_every_kind_with_the_macro_levers_set(tmp_path):
    improved = preset("improved")
    assert (improved.runs, improved.steps) == (30, 1_000_000)
    acquire = improved.agent("acquire")
    assert acquire.learning.macro_values == "intra_option"
    assert acquire.discovery.subgoal == "approach"
    assert {"acquire-paper", "acquire-unreachable", "doorway-paper"} <= set(improved.names)
    out = tmp_path / "imp"
    assert main(["run", "--preset", "improved", "--out", str(out), "--runs", "1", "--steps",
                 "2000", "--curve-stride", "500", "--workers", "1", "--no-plot"]) == 0  # fmt: skip
    runs = {r["agent"] for r in json.loads((out / "summary.json").read_text())["runs"]}
    assert runs == set(improved.names)
    assert 'macro_values = "intra_option"' in (out / "config.toml").read_text()


def _round_trip(cfg: ExperimentConfig, folder: Path) -> ExperimentConfig:
    """``cfg`` written as an experiment folder's config.toml (beside its world) and read back."""
    from acquire_pymunk import load_scenario
    from acquire_pymunk.scenario import scenario_to_toml

    (folder / "scenario.toml").write_text(scenario_to_toml(load_scenario(cfg.scenario)))
    (folder / "config.toml").write_text(config_to_toml(cfg, scenario_file="scenario.toml"))
    back = config_from_toml(folder / "config.toml")
    assert back.scenario == str(folder / "scenario.toml")
    return replace(back, scenario=cfg.scenario)


def test_a_config_toml_round_trips_the_macro_levers(tmp_path):
    cfg = with_overrides(ExperimentConfig(), ["macro_values=intra_option", "subgoal=region",
                                              "interruption=true", "subgoal_initiation=room",
                                              "candidate_order=nearest"])  # fmt: skip
    back = _round_trip(cfg, tmp_path)
    assert back == cfg and back.agent("acquire").discovery.subgoal == "region"
    with pytest.raises(ConfigError, match="subgoal"):
        with_overrides(ExperimentConfig(), ["subgoal=door"])


def test_overrides_are_validated():
    cfg = with_overrides(ExperimentConfig(), ["alpha=0.1", "filter=auto", "interruption=true"])
    acquire, primitive = cfg.agent("acquire"), cfg.agent("primitive")
    assert acquire.learning.alpha == primitive.learning.alpha == 0.1  # every agent that has it
    assert acquire.discovery.filter == "auto"
    assert primitive.learning.interruption is True and primitive.discovery is None
    for bad, text in [
        (["alpah=0.1"], "unknown parameter"),
        (["alpha"], "KEY=VALUE"),
        (["alpha=fast"], "not a valid float"),
        (["alpha=2.0"], "alpha"),
        (["k=ten"], "not a valid int"),
        (["auto.prune_age=100"], "unknown parameter"),  # the auto filter's own thresholds
        (["macro_initial_value=0.5"], "unknown parameter"),  # left: measured no gain
    ]:
        with pytest.raises(ConfigError, match=text):
            with_overrides(ExperimentConfig(), bad)


def test_cli_rejects_bad_settings_before_running(tmp_path, capsys):
    out = tmp_path / "x"
    assert main(["run", "--set", "gamma=7", "--out", str(out), *TINY]) == 2
    assert "--set gamma" in capsys.readouterr().err
    assert main(["run", "--scenario", "nowhere", "--out", str(out), *TINY]) == 2
    with pytest.raises(SystemExit) as done:  # argparse: a one-line usage error
        main(["run", "--runs", "0", "--out", str(out)])
    assert done.value.code == 2
    assert not out.exists()  # nothing started


def test_config_round_trips_through_toml(tmp_path):
    cfg = with_overrides(preset("quick"), ["epsilon=0.05", "max_macros=7"])
    assert _round_trip(cfg, tmp_path) == cfg


def test_seeds_are_spawned_from_one_root():
    seeds = [run_seed(0, k) for k in range(30)]
    assert len(set(seeds)) == 30 and seeds == [run_seed(0, k) for k in range(30)]
    assert run_seed(1, 0) != run_seed(0, 0)


def tiny(tmp_path, **kw) -> ExperimentConfig:
    base = {"agents": ("primitive", "scripted"), "runs": 2, "steps": 3000, "curve_stride": 500}
    return ExperimentConfig(**{**base, **kw})


def test_results_are_npz_readable_without_pickle_and_summary_has_the_keys(tmp_path):
    cfg = tiny(tmp_path, agents=("doorway",))
    run_experiment(cfg, tmp_path, LocalExecutor(1))
    with np.load(tmp_path / "runs" / "doorway-0.npz", allow_pickle=False) as z:
        assert z["curve"].shape == (6,)
        assert json.loads(str(z["meta"]))["agent"] == "doorway"
        assert z["macro_histograms"].shape == (2, 10, 20)
    summary = json.loads((tmp_path / "summary.json").read_text())
    run = summary["runs"][0]
    assert {"agent", "seed", "total_reward", "curve_stride", "macros"} <= set(run)
    assert {
        "created_at",
        "executions",
        "successes",
        "subgoal_x",
        "subgoal_y",
        "near_doorway",
    } <= set(run["macros"][0])
    assert (tmp_path / "config.toml").exists()


def test_rerunning_keeps_finished_runs_and_refuses_another_config(tmp_path):
    cfg = tiny(tmp_path)
    run_experiment(cfg, tmp_path, LocalExecutor(1))
    stamps = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "runs").glob("*.npz")}
    run_experiment(cfg, tmp_path, LocalExecutor(1))  # nothing to do
    assert stamps == {p.name: p.stat().st_mtime_ns for p in (tmp_path / "runs").glob("*.npz")}
    other = tiny(tmp_path, steps=3500)
    with pytest.raises(ConfigError, match="different experiment"):
        run_experiment(other, tmp_path, LocalExecutor(1))
    results = run_experiment(other, tmp_path, LocalExecutor(1), force=True)
    assert {r.steps for r in results} == {3500}


def test_the_same_experiment_can_be_extended_with_more_agents(tmp_path):
    run_experiment(tiny(tmp_path, agents=("primitive",)), tmp_path, LocalExecutor(1))
    stamp = (tmp_path / "runs" / "primitive-0.npz").stat().st_mtime_ns
    results = run_experiment(tiny(tmp_path, agents=("scripted",)), tmp_path, LocalExecutor(1))
    assert sorted(r.name for r in results) == [
        "primitive-0",
        "primitive-1",
        "scripted-0",
        "scripted-1",
    ]
    assert (tmp_path / "runs" / "primitive-0.npz").stat().st_mtime_ns == stamp
    stored = config_from_toml(tmp_path / "config.toml")
    assert stored.names == ("primitive", "scripted")
    with pytest.raises(ConfigError, match=r"config\.toml differs: "):
        run_experiment(tiny(tmp_path, agents=("scripted",), seed=4), tmp_path, LocalExecutor(1))


def test_sigkill_mid_experiment_then_resume_matches_an_uninterrupted_run(tmp_path):
    args = ["run", "--agent", "primitive", "scripted", "--runs", "3", "--steps", "8000",
            "--curve-stride", "500", "--workers", "1", "--no-plot"]  # fmt: skip
    reference, killed = tmp_path / "reference", tmp_path / "killed"
    assert main([*args, "--out", str(reference)]) == 0
    proc = subprocess.Popen(
        [sys.executable, "-m", "acquire_pymunk.cli", *args, "--out", str(killed)],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while not list((killed / "runs").glob("*.npz")) and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = {p.name: p.stat().st_mtime_ns for p in (killed / "runs").glob("*.npz")}
    assert 1 <= len(before) < 6, "the kill should land in the middle of the experiment"
    assert main([*args, "--out", str(killed)]) == 0
    after = {p.name: p.stat().st_mtime_ns for p in (killed / "runs").glob("*.npz")}
    assert len(after) == 6
    assert all(after[n] == t for n, t in before.items())  # finished runs were not redone
    ref = {r.name: r for r in load_results(reference)}
    for r in load_results(killed):
        assert r.same_outcome(ref[r.name]), r.name
    assert not list((killed / "runs").glob(".*.tmp"))


def test_a_tiny_four_rooms_experiment_end_to_end(tmp_path):
    cfg = ExperimentConfig(
        scenario="four_rooms",
        agents=("acquire", "doorway", "primitive", "scripted"),
        runs=2,
        steps=3000,
        curve_stride=500,
    )
    results = run_experiment(cfg, tmp_path, LocalExecutor(2))
    assert len(results) == 8
    doorway = load_run(tmp_path / "runs" / "doorway-1.npz")
    assert doorway.macro_names == ["doorway-A", "doorway-B", "doorway-C", "doorway-D"]
    assert doorway.macro_histograms.shape == (4, 20, 20)
    report = write_report(tmp_path)
    text = report.read_text()
    assert "four_rooms" in text and "| doorway | 2 |" in text
    assert f"acquire-pymunk run --config {tmp_path}/config.toml --out {tmp_path}" in text
    for name in ("fig2_left_subgoals.png", "fig2_right_reward.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"


def test_plot_command(tmp_path, capsys):
    assert main(["run", "--agent", "scripted", *TINY, "--out", str(tmp_path)]) == 0
    (tmp_path / "report.md").unlink()
    assert main(["plot", str(tmp_path)]) == 0
    assert (tmp_path / "report.md").exists()
    assert main(["plot", str(tmp_path / "nothing")]) == 2


# ---- Dask ---------------------------------------------------------------------------------------


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def dask_scheduler(tmp_path_factory):
    pytest.importorskip(
        "distributed", reason="the Dask extra is not installed: pip install 'acquire_pymunk[dask]'"
    )
    dask = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")
    if dask is None:
        pytest.skip("the dask command is not installed: pip install 'acquire_pymunk[dask]'")
    from distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = tmp_path_factory.mktemp("dask")
    common = {"stdout": subprocess.DEVNULL, "start_new_session": True}
    scheduler = subprocess.Popen(
        [dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
        stderr=open(logs / "scheduler.log", "w"),  # noqa: SIM115 - closed with the process
        **common,
    )
    worker = subprocess.Popen(
        [dask, "worker", address, "--nworkers", "2", "--nthreads", "1", "--no-dashboard",
         "--local-directory", str(logs)],
        stderr=open(logs / "worker.log", "w"),  # noqa: SIM115
        **common,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                with Client(address, timeout=5) as client:
                    client.wait_for_workers(2, timeout=60)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        yield address
    finally:
        for proc in (worker, scheduler):
            os.killpg(proc.pid, signal.SIGTERM)
        for proc in (worker, scheduler):
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)


def test_a_tiny_experiment_on_a_real_dask_cluster(dask_scheduler, tmp_path, capsys):
    args = ["run", "--agent", "primitive", "scripted", *TINY, "--no-plot"]
    assert main([*args, "--scheduler", dask_scheduler, "--out", str(tmp_path / "dask")]) == 0
    assert main([*args, "--out", str(tmp_path / "local")]) == 0
    local = {r.name: r for r in load_results(tmp_path / "local")}
    remote = load_results(tmp_path / "dask")
    assert len(remote) == 4
    for r in remote:
        assert r.same_outcome(local[r.name])  # same seeds, same results, wherever they ran


def test_a_tuning_and_a_study_on_a_real_dask_cluster_equal_their_local_runs(
    dask_scheduler, tmp_path
):
    """Trials and a study's folders spread over two Dask workers give what one local process
    gives: the same trials, the same tuned agent, the same tables."""
    tune = ["tune", "primitive", "--space", "initial_value=0.3,1.0", "--runs", "2",
            "--steps", "3000", "--seed", "5"]  # fmt: skip
    assert main([*tune, "--scheduler", dask_scheduler, "--out", str(tmp_path / "t-dask")]) == 0
    assert main([*tune, "--workers", "1", "--out", str(tmp_path / "t-local")]) == 0
    for name in ("trials.csv", "tuned.toml"):
        assert (tmp_path / "t-dask" / name).read_text() == (tmp_path / "t-local" / name).read_text()
    study = tmp_path / "s.toml"
    study.write_text(
        '[study]\nname = "s"\n[[folders]]\nname = "f"\nagents = ["primitive", "doorway"]\n'
        'runs = 2\nsteps = 3000\nseed = 9\ncurve_stride = 1000\n[[tables]]\nname = "t"\n'
        'folders = ["f"]\npairs = [["doorway", "primitive"]]\nat = [3000]\n'
    )
    assert (
        main(["study", str(study), "--scheduler", dask_scheduler, "-o", str(tmp_path / "sd")]) == 0
    )
    assert main(["study", str(study), "--workers", "1", "-o", str(tmp_path / "sl")]) == 0
    assert (tmp_path / "sd" / "tables.md").read_text() == (
        tmp_path / "sl" / "tables.md"
    ).read_text()


def test_dask_scheduler_from_the_environment(dask_scheduler, tmp_path, monkeypatch):
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", dask_scheduler)
    assert main(["run", "--agent", "scripted", *TINY, "--no-plot", "--out", str(tmp_path)]) == 0
    assert len(load_results(tmp_path)) == 2


def test_a_config_of_the_older_layout_is_a_clear_error(tmp_path):
    """acquire_pymunk 0.1 wrote one [learning] table for every agent; this version keeps each
    agent's whole configuration and says which version reads the older folder."""
    path = tmp_path / "config.toml"
    path.write_text('scenario = "two_rooms"\nagents = ["acquire"]\n[learning]\nalpha = 0.05\n')
    with pytest.raises(ConfigError, match=r"acquire_pymunk 0\.1") as err:
        config_from_toml(path)
    assert str(path) in str(err.value)


def test_an_agent_with_the_same_name_and_another_configuration_is_refused(tmp_path):
    run_experiment(tiny(tmp_path, agents=("primitive",)), tmp_path, LocalExecutor(1))
    other = with_overrides(tiny(tmp_path, agents=("primitive",)), ["alpha=0.2"])
    with pytest.raises(ConfigError, match="'primitive' ran with another configuration"):
        run_experiment(other, tmp_path, LocalExecutor(1))


def test_each_discovering_learner_gets_its_map_of_subgoals(tmp_path):
    from acquire_pymunk.cli import main

    out = tmp_path / "two"
    assert main(["run", "--agent", "acquire", "eigenoptions", "--runs", "1", "--steps", "3000",
                 "--workers", "1", "--out", str(out)]) == 0  # fmt: skip
    assert (out / "fig2_left_subgoals.png").exists() and (
        out / "fig2_left_eigenoptions.png"
    ).exists()
    assert (
        "![eigenoptions: subgoal locations](fig2_left_eigenoptions.png)"
        in (out / "report.md").read_text()
    )


def test_a_peers_map_of_subgoals_is_titled_with_its_name(tmp_path, monkeypatch):
    """acQuire's map keeps the paper's title; a graph peer's, first or not, names the peer."""
    from acquire_pymunk.cli import main
    from acquire_pymunk.experiments import figures

    titled, draw = [], figures.fig2_left
    monkeypatch.setattr(figures, "fig2_left", lambda *a, **k: titled.append(k.get("agent"))
                        or draw(*a, **k))  # fmt: skip
    for agents in (["eigenoptions", "acquire"], ["acquire", "louvain"]):
        assert main(["run", "--agent", *agents, "--runs", "1", "--steps", "2000", "--workers",
                     "1", "--out", str(tmp_path / agents[0])]) == 0  # fmt: skip
    assert titled == ["`eigenoptions`", "`acquire`", None, "`louvain`"]
