"""Every bad input ends in one clear line, a non-zero exit, no traceback, and nothing written.

The corpus: command lines, scenario files at the extremes, damaged and foreign result folders,
errors inside worker processes, Ctrl-C, and the environment's API.
"""

from __future__ import annotations

import glob
import json
import os
import pickle
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import acquire_pymunk as ap
from acquire_pymunk import ConfigError, ForagingEnv, ScenarioError, load_scenario
from acquire_pymunk.cli import main
from acquire_pymunk.experiments import ExperimentConfig, LocalExecutor, run_experiment
from acquire_pymunk.experiments.runner import load_results
from acquire_pymunk.scenario import bundled_scenario_dir

TWO_ROOMS = (bundled_scenario_dir() / "two_rooms.toml").read_text()
TINY = ["--runs", "2", "--steps", "3000", "--curve-stride", "500", "--workers", "1"]


def exit_code(argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as done:  # argparse
        return int(done.code or 0)


def files_under(path: Path) -> dict[str, bytes | None]:
    """Every file below ``path`` with its content (None for non-files), to compare snapshots."""
    out: dict[str, bytes | None] = {}
    for p in sorted(path.rglob("*")):
        rel = str(p.relative_to(path))
        out[rel] = p.read_bytes() if p.is_file() and not p.is_symlink() else None
    return out


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _world(tmp: Path, name: str, text: str) -> str:
    path = tmp / f"{name}.toml"
    path.write_text(text)
    return str(path)


def _sub(pattern: str, replacement: str) -> str:
    changed = re.sub(pattern, replacement, TWO_ROOMS, count=1, flags=re.M)
    assert changed != TWO_ROOMS, pattern
    return changed


BAD_WORLDS = {
    "coordinate-1e308": (_sub(r"^max = \[20\.0, 10\.0\]", "max = [1e308, 10.0]"), "±10000"),
    "span-overflow": (_sub(r"^min = \[0\.0, 0\.0\]", "min = [-1.7e308, 0.0]"), "±10000"),
    "coordinate-nan": (_sub(r"^min = \[0\.0, 0\.0\]", "min = [nan, 0.0]"), "must be finite"),
    "coordinate-inf": (_sub(r"^max = \[20\.0, 10\.0\]", "max = [inf, 10.0]"), "must be finite"),
    "room-narrower-than-robot": (
        _sub(r"^max = \[10\.0, 10\.0\]", "max = [10.0, 0.8]").replace(
            "start = [5.0, 1.0]", "start = [5.0, 0.4]"
        ),
        "the robot needs more than its diameter",
    ),
    "room-too-small-for-random-food": (
        _sub(r'^respawn = "room_centre"', 'respawn = "random_point"')
        .replace("min = [10.0, 0.0]\nmax = [20.0, 10.0]", "min = [10.0, 3.0]\nmax = [11.9, 7.0]")
        .replace("width = 3.0", "width = 1.5"),
        "random_point food needs more than two robot diameters",
    ),
    "no-linear-accelerations": (
        _sub(r"^linear_accelerations = \[.*\]", "linear_accelerations = []"),
        "must list 1 to 16",
    ),
    "no-angular-accelerations": (
        _sub(r"^angular_accelerations = \[.*\]", "angular_accelerations = []"),
        "must list 1 to 16",
    ),
    "30000-sonars": (
        _sub(
            r"^sonar_bearings_deg = \[.*\]",
            "sonar_bearings_deg = ["
            + ", ".join(f"{-179.9 + i * 0.0119:.4f}" for i in range(30_000))
            + "]",
        ),
        "at most 64 sonars",
    ),
    "huge-sonar-range": (
        _sub(r"^sonar_range = 30\.0", "sonar_range = 1e300"),
        "±20000",
    ),
    "huge-robot": (_sub(r"^radius = 0\.5", "radius = 1e200"), "±20000"),
    "obstacle-astride-two-rooms": (
        TWO_ROOMS + "\n[[obstacles]]\nmin = [8.0, 0.5]\nmax = [12.0, 1.0]\n",
        "obstacles[0] = {'min': [8.0, 0.5], 'max': [12.0, 1.0]}: must lie inside one room",
    ),
    "obstacles-cut-the-food-off": (  # a partition across room B, wall to wall
        TWO_ROOMS + "\n[[obstacles]]\nmin = [12.0, 0.0]\nmax = [12.5, 10.0]\n",
        "no path from robot.start to within eating distance of the centre of room 'B'",
    ),
    "not-toml": ("rooms = [[[", "not valid TOML"),
    "not-utf8": (None, "not UTF-8 text"),
}


# ---- scenario files -----------------------------------------------------------------------------


@pytest.mark.parametrize("case", sorted(BAD_WORLDS), ids=str)
def test_extreme_scenarios_are_refused_naming_the_file_and_field(case, tmp_path, capsys):
    text, message = BAD_WORLDS[case]
    path = tmp_path / f"{case}.toml"
    if text is None:
        path.write_bytes(b'name = "\xff\xfe"\n')
    else:
        path.write_text(text)
    t0 = time.monotonic()
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert time.monotonic() - t0 < 5.0
    assert message in str(err.value) and str(path) in str(err.value)
    before = files_under(tmp_path)
    assert exit_code(["scenario", "show", str(path)]) == 2
    assert exit_code(["validate", str(path), "--rollouts", "1", "--steps", "10"]) == 2
    out = tmp_path / "exp"
    assert exit_code(["run", "--scenario", str(path), *TINY, "--out", str(out)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 3 and all(line.startswith("error: ") for line in lines)
    assert files_under(tmp_path) == before  # nothing written, no experiment folder


def test_a_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + TWO_ROOMS.encode())
    assert load_scenario(path) == load_scenario("two_rooms")


def test_a_world_of_too_many_rooms_is_refused_before_it_is_built():
    from acquire_pymunk import n_room_scenario

    with pytest.raises(ScenarioError, match="2 <= n <= 256"):
        n_room_scenario(100_000, "grid")


# ---- the command line ---------------------------------------------------------------------------

CLI_CASES = {
    "out-is-a-file": (["run", "--agent", "scripted", "--out", "{tmp}/afile"], "is a file"),
    "out-under-a-file": (
        ["run", "--agent", "scripted", "--out", "{tmp}/afile/sub"],
        "which is a file",
    ),
    "out-dev-null": (["run", "--agent", "scripted", "--out", "/dev/null"], "is a file"),
    "out-empty": (["run", "--agent", "scripted", "--out", ""], "must name a folder"),
    "steps-1e13": (["run", "--steps", "10000000000000", "--out", "{tmp}/x"], "--steps"),
    "steps-2^63": (["run", "--steps", "9223372036854775808", "--out", "{tmp}/x"], "--steps"),
    "steps-over-limit": (  # the config's limit, said as every --steps says it
        ["run", "--steps", "200000000", "--out", "{tmp}/x"],
        "[1, 100,000,000]",
    ),
    "steps-zero": (["run", "--steps", "0", "--out", "{tmp}/x"], "--steps"),
    "steps-text": (["run", "--steps", "many", "--out", "{tmp}/x"], "not an integer"),
    "runs-zero": (["run", "--runs", "0", "--out", "{tmp}/x"], "--runs"),
    "runs-over-limit": (["run", "--runs", "20000", "--out", "{tmp}/x"], "[1, 10,000]"),
    "out-not-utf8": (["run", "--agent", "scripted", "--out", "{tmp}/\udcff"], "not UTF-8"),
    "name-not-utf8": (
        ["run", "--agent", "scripted", "--name", "\udcfe", "--out", "{tmp}/x"],
        "not UTF-8",
    ),
    "watch-out-not-utf8": (["watch", "{tmp}/x", "-o", "{tmp}/w\udcff.png"], "not UTF-8"),
    "watch-steps-1e9": (["watch", "{tmp}/x", "--steps", "1000000000"], "[1, 1,000,000]"),
    "evaluate-steps-0": (["evaluate", "{tmp}/x", "--steps", "0"], "[1, 100,000,000]"),
    "seed-negative": (["run", "--seed", "-1", "--out", "{tmp}/x"], "--seed"),
    "stride-over-steps": (
        ["run", "--steps", "1000", "--curve-stride", "2000", "--out", "{tmp}/x"],
        "exceeds steps",
    ),
    "max-macros-1e30": (
        ["run", "--set", "max_macros=1000000000000000000000000000000", "--out", "{tmp}/x"],
        "max_macros",
    ),
    "macro-timeout-1e12": (
        ["run", "--set", "macro_timeout=1000000000000", "--out", "{tmp}/x"],
        "macro_timeout",
    ),
    "k-zero": (["run", "--set", "k=0", "--out", "{tmp}/x"], "--set k"),
    "alpha-nan": (["run", "--set", "alpha=nan", "--out", "{tmp}/x"], "--set alpha"),
    "removed-lever-macro-policy": (  # levers measured as no gain left the package
        ["run", "--set", "macro_policy=door_controller", "--out", "{tmp}/x"],
        "unknown parameter",
    ),
    "removed-lever-macro-tilings": (
        ["run", "--set", "macro_tilings=4", "--out", "{tmp}/x"],
        "unknown parameter",
    ),
    "macro-features-unknown": (
        ["run", "--set", "macro_features=door", "--out", "{tmp}/x"],
        "macro_features",
    ),
    "candidate-order-unknown": (
        ["run", "--set", "candidate_order=closest", "--out", "{tmp}/x"],
        "--set candidate_order",
    ),
    "removed-lever-macro-action-gap": (
        ["run", "--set", "macro_action_gap=0.5", "--out", "{tmp}/x"],
        "unknown parameter",
    ),
    "macro-replay-too-many": (
        ["run", "--set", "macro_replay=100", "--out", "{tmp}/x"],
        "macro_replay",
    ),
    "removed-lever-warm-start": (
        ["run", "--set", "macro_replay_warm_start=true", "--out", "{tmp}/x"],
        "unknown parameter",
    ),
    "removed-lever-macro-shaping": (
        ["run", "--set", "macro_shaping=0.1", "--out", "{tmp}/x"],
        "unknown parameter",
    ),
    "set-unknown": (["run", "--set", "alhpa=0.1", "--out", "{tmp}/x"], "unknown parameter"),
    "set-bare": (["run", "--set", "--out", "{tmp}/x"], "--set"),
    "set-twice": (["run", "--set", "alpha=0.1", "alpha=0.2", "--out", "{tmp}/x"], "twice"),
    "filter-contradiction": (
        ["run", "--filter", "paper", "--set", "filter=auto", "--out", "{tmp}/x"],
        "contradicts",
    ),
    "agent-unknown": (["run", "--agent", "wizard", "--out", "{tmp}/x"], "'wizard': unknown"),
    "agent-file-missing": (["run", "--agent", "{tmp}/no.toml", "--out", "{tmp}/x"], "no.toml"),
    "preset-unknown": (["run", "--preset", "huge", "--out", "{tmp}/x"], "invalid choice"),
    "scenario-unknown": (["run", "--scenario", "nowhere", "--out", "{tmp}/x"], "nowhere"),
    "workers-zero": (["run", "--workers", "0", "--out", "{tmp}/x"], "--workers"),
    "scheduler-not-a-url": (["run", "--scheduler", "not a url", "--out", "{tmp}/x"], "tcp://"),
    "scheduler-http": (["run", "--scheduler", "http://h:80", "--out", "{tmp}/x"], "tcp://"),
    "scheduler-no-port": (["run", "--scheduler", "tcp://host", "--out", "{tmp}/x"], "tcp://"),
    "connect-timeout-zero": (
        ["run", "--scheduler", "tcp://h:1", "--connect-timeout", "0", "--out", "{tmp}/x"],
        "--connect-timeout",
    ),
    "validate-rollouts-zero": (["validate", "--rollouts", "0"], "--rollouts"),
    "validate-steps-zero": (["validate", "--steps", "0"], "--steps"),
    "validate-seed-negative": (["validate", "--seed", "-3"], "--seed"),
    "validate-unknown-world": (["validate", "nowhere"], "nowhere"),
    "simulate-frames-zero": (
        ["simulate", "two_rooms", "--frames", "0", "--out", "{tmp}/a.gif"],
        "--frames",
    ),
    "simulate-steps-zero": (
        ["simulate", "two_rooms", "--steps", "0", "--out", "{tmp}/a.png"],
        "--steps",
    ),
    "simulate-bad-suffix": (["simulate", "two_rooms", "--out", "{tmp}/a.txt"], ".png"),
    "simulate-out-under-a-file": (
        ["simulate", "two_rooms", "--steps", "5", "--out", "{tmp}/afile/a.png"],
        "afile",
    ),
    "new-one-room": (["scenario", "new", "--rooms", "1", "-o", "{tmp}/w.toml"], "--rooms"),
    "new-many-rooms": (["scenario", "new", "--rooms", "100000", "-o", "{tmp}/w.toml"], "--rooms"),
    "new-room-size-nan": (
        ["scenario", "new", "--rooms", "3", "--room-size", "nan", "-o", "{tmp}/w.toml"],
        "--room-size",
    ),
    "new-room-size-negative": (
        ["scenario", "new", "--rooms", "3", "--room-size", "-2", "-o", "{tmp}/w.toml"],
        "--room-size",
    ),
    "new-door-wider-than-wall": (
        ["scenario", "new", "--rooms", "3", "--door-width", "20", "-o", "{tmp}/w.toml"],
        "width",
    ),
    "new-output-under-a-file": (
        ["scenario", "new", "--rooms", "3", "-o", "{tmp}/afile/w.toml"],
        "afile",
    ),
    "show-unknown": (["scenario", "show", "nowhere"], "nowhere"),
    "plot-nowhere": (["plot", "{tmp}/nothing"], "not an experiment folder"),
    "plot-a-file": (["plot", "{tmp}/afile"], "not an experiment folder"),
    "no-subcommand": ([], "required"),
    "unknown-subcommand": (["fly"], "invalid choice"),
}


@pytest.mark.parametrize("case", sorted(CLI_CASES), ids=str)
def test_bad_command_lines_fail_in_one_line_and_write_nothing(case, tmp_path, capsys):
    argv, message = CLI_CASES[case]
    (tmp_path / "afile").write_text("not a folder")
    before = files_under(tmp_path)
    t0 = time.monotonic()
    code = exit_code([a.replace("{tmp}", str(tmp_path)) for a in argv])
    assert time.monotonic() - t0 < 10.0
    captured = capsys.readouterr()
    assert code != 0
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), captured.err
    assert message in lines[0] and "Traceback" not in captured.err
    assert files_under(tmp_path) == before


def test_a_scheduler_with_nothing_listening_fails_within_ten_seconds(tmp_path, capsys):
    pytest.importorskip("distributed", reason="the Dask extra is not installed")
    address = f"tcp://127.0.0.1:{_free_port()}"
    t0 = time.monotonic()
    code = main(
        ["run", "--agent", "scripted", "--scheduler", address, "--out", str(tmp_path / "x")]
    )
    assert time.monotonic() - t0 < 15.0  # 10 s of waiting, and the import of distributed
    err = capsys.readouterr().err
    assert code == 2 and "no Dask scheduler answered within 10 s" in err
    assert err.count("\n") == 1 and not (tmp_path / "x").exists()


def test_ctrl_c_says_how_many_runs_are_kept_and_exits_130(tmp_path):
    out = tmp_path / "exp"
    args = ["run", "--agent", "primitive", "scripted", "--runs", "6", "--steps", "20000",
            "--workers", "2", "--no-plot", "--out", str(out)]  # fmt: skip
    proc = subprocess.Popen(
        [sys.executable, "-m", "acquire_pymunk.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        # a test run started in the background (`make test &`) ignores SIGINT, and a child
        # inherits that: give the child the default, as a terminal would
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120
    while not glob.glob(str(out / "runs" / "*.npz")) and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    kept = len(list((out / "runs").glob("*.npz")))
    assert proc.returncode == 130, f"exit {proc.returncode} with {kept} runs kept: {err[-500:]}"
    assert err.strip() == (
        f"interrupted: {kept} finished run(s) kept in {out / 'runs'}; "
        "run the same command again to resume"
    )
    assert 1 <= kept < 12 and not list((out / "runs").glob(".*.tmp"))


# ---- errors inside worker processes -------------------------------------------------------------


def test_config_errors_survive_pickling_whole():
    err = ScenarioError("rooms[1].max", [0, -1], "sizes must be positive", "w.toml")
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is ScenarioError and str(back) == str(err)
    assert (back.field, back.value, back.problem, back.source) == (
        "rooms[1].max", [0, -1], "sizes must be positive", "w.toml",
    )  # fmt: skip


def _fails_on_odd(task: int) -> int:
    if task % 2:
        raise ConfigError("food", [task, 0], "must be a point inside the world", f"run {task}")
    time.sleep(0.05 * task)
    return task


@pytest.mark.parametrize("workers", [1, 2], ids=["in-process", "process-pool"])
def test_an_error_in_a_run_arrives_as_the_same_message(workers):
    got: list[int] = []
    with pytest.raises(ConfigError) as err:
        for value in LocalExecutor(workers).map_unordered(_fails_on_odd, [0, 1, 2, 4]):
            got.append(value)
    assert str(err.value) == "run 1: food = [1, 0]: must be a point inside the world"
    assert 0 in got  # the run finished before the failure is kept


# ---- damaged and foreign result folders ---------------------------------------------------------


def _tiny(tmp_path: Path, **kw) -> ExperimentConfig:
    base = {"agents": ("primitive", "scripted"), "runs": 2, "steps": 3000, "curve_stride": 500}
    return ExperimentConfig(**{**base, **kw})


def _damage(runs: Path, how: str) -> str:
    """Damage one run file in a way; return its name."""
    target = runs / "primitive-1.npz"
    if how == "truncated":
        data = target.read_bytes()
        target.write_bytes(data[: len(data) // 2])
    elif how == "garbage":
        target.write_bytes(os.urandom(300))
    elif how == "empty":
        target.write_bytes(b"")
    elif how == "object-array":
        target.unlink()
        with open(target, "wb") as f:
            np.savez(f, curve=np.array([{"a": 1}], dtype=object), meta=np.array("{}"))
    elif how == "missing-key":
        with np.load(target) as z:
            arrays = {k: z[k] for k in z.files if k != "macro_histograms"}
        with open(target, "wb") as f:
            np.savez(f, **arrays)
    elif how == "bad-meta":
        with np.load(target) as z:
            arrays = {k: z[k] for k in z.files}
        arrays["meta"] = np.array("[1, 2]")
        with open(target, "wb") as f:
            np.savez(f, **arrays)
    elif how == "short-curve":
        with np.load(target) as z:
            arrays = {k: z[k] for k in z.files}
        arrays["curve"] = arrays["curve"][:3]
        with open(target, "wb") as f:
            np.savez(f, **arrays)
    elif how in _EDITS:  # hand-edited, but well-formed
        _edit(target, *_EDITS[how])
    elif how == "directory":
        target.unlink()
        target.mkdir()
    elif how == "dangling-link":
        target.unlink()
        target.symlink_to(runs / "gone.npz")
    else:  # pragma: no cover
        raise AssertionError(how)
    return target.name


def _one_macro(xy=(2.0, 3.0), hist=(10, 20)) -> dict:
    return {
        "macro_created_at": np.array([0]), "macro_executions": np.array([2]),
        "macro_successes": np.array([1]), "macro_subgoal_xy": np.array([xy]),
        "macro_dropped": np.array([False]), "macro_histograms": np.zeros((1, *hist), np.int32),
    }  # fmt: skip


_EDITS = {  # (meta changes, array changes) of a run file that still loads
    "nan-total": ({"total_reward": float("nan")}, {}),
    "inf-seconds": ({"seconds": float("inf")}, {}),
    "total-vs-curve": ({"total_reward": 99999.0}, {}),
    "falling-curve": ({}, {"curve": np.array([5, 4, 4, 4, 4, 4])}),
    "inf-subgoal": ({"macro_names": ["m"]}, _one_macro(xy=(float("inf"), 1.0))),
    "histogram-shape": ({"macro_names": ["m"]}, _one_macro(hist=(3, 3))),
    "more-successes": ({"macro_names": ["m"]}, {**_one_macro(), "macro_successes": np.array([9])}),
}


def _edit(target: Path, meta_changes: dict, array_changes: dict) -> None:
    with np.load(target) as z:
        arrays = {k: z[k] for k in z.files}
    meta = {**json.loads(str(arrays.pop("meta"))), **meta_changes}
    arrays.update(array_changes)
    text = json.dumps(meta)  # NaN and inf as JSON's extensions, as a hand edit would write them
    with open(target, "wb") as f:
        np.savez(f, **arrays, meta=np.array(text))


DAMAGE = [
    "truncated", "garbage", "empty", "object-array", "missing-key", "bad-meta", "short-curve",
    "directory", "dangling-link", *_EDITS,
]  # fmt: skip


@pytest.mark.parametrize("how", DAMAGE)
def test_a_damaged_run_file_is_set_aside_and_redone(how, tmp_path, caplog):
    cfg = _tiny(tmp_path)
    reference = {r.name: r for r in run_experiment(cfg, tmp_path / "ref", LocalExecutor(1))}
    out = tmp_path / "exp"
    run_experiment(cfg, out, LocalExecutor(1))
    name = _damage(out / "runs", how)
    with caplog.at_level("WARNING", logger="acquire_pymunk"):
        assert len(load_results(out)) == 3  # plot and summaries skip it, with a warning
    assert name in caplog.text
    caplog.clear()
    with caplog.at_level("WARNING", logger="acquire_pymunk"):
        results = run_experiment(cfg, out, LocalExecutor(1))
    assert name in caplog.text and "moved to" in caplog.text
    assert len(results) == 4
    for r in results:
        assert r.same_outcome(reference[r.name]), r.name
    corrupt = list((out / "runs" / "corrupt").iterdir())
    assert [p.name for p in corrupt] == [name]


@pytest.mark.parametrize(
    "how, reason",
    [
        ("other-steps", "3500 steps"),
        ("renamed", "holds run primitive-0, not scripted-1"),
        ("other-agent", "agent 'doorway' is not among"),
        ("run-index-outside", "run index 5 is outside"),
        ("other-seed", "has seed"),
    ],
)
def test_a_foreign_run_file_is_refused_by_run_and_plot(how, reason, tmp_path, capsys):
    cfg = _tiny(tmp_path)
    out, other = tmp_path / "exp", tmp_path / "other"
    run_experiment(cfg, out, LocalExecutor(1))
    runs = out / "runs"
    if how == "other-steps":
        run_experiment(_tiny(tmp_path, steps=3500), other, LocalExecutor(1))
        (runs / "primitive-1.npz").write_bytes((other / "runs" / "primitive-1.npz").read_bytes())
    elif how == "renamed":
        (runs / "scripted-1.npz").write_bytes((runs / "primitive-0.npz").read_bytes())
    elif how == "other-agent":
        run_experiment(_tiny(tmp_path, agents=("doorway",)), other, LocalExecutor(1))
        (runs / "doorway-0.npz").write_bytes((other / "runs" / "doorway-0.npz").read_bytes())
    elif how == "run-index-outside":
        run_experiment(_tiny(tmp_path, runs=6, agents=("scripted",)), other, LocalExecutor(1))
        (runs / "scripted-5.npz").write_bytes((other / "runs" / "scripted-5.npz").read_bytes())
    else:
        run_experiment(_tiny(tmp_path, seed=9), other, LocalExecutor(1))
        (runs / "primitive-1.npz").write_bytes((other / "runs" / "primitive-1.npz").read_bytes())
    before = files_under(out)
    argv = ["run", "--agent", "primitive", "scripted", *TINY, "--out", str(out)]
    assert exit_code(argv) == 2
    assert exit_code(["plot", str(out)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 2 and all(line.startswith("error: ") for line in lines)
    assert all(reason in line and "does not belong" in line for line in lines)
    assert files_under(out) == before  # nothing written, nothing moved


def test_a_corrupt_config_is_named(tmp_path, capsys):
    out = tmp_path / "exp"
    run_experiment(_tiny(tmp_path), out, LocalExecutor(1))
    (out / "config.toml").write_text("runs = [")
    before = files_under(out)
    assert exit_code(["plot", str(out)]) == 2
    assert exit_code(["run", "--agent", "scripted", *TINY, "--out", str(out)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 2 and all("config.toml" in line for line in lines)
    assert files_under(out) == before


def test_a_folder_without_finished_runs_takes_a_corrected_config(tmp_path):
    out = tmp_path / "exp"
    (out / "runs").mkdir(parents=True)
    from acquire_pymunk.experiments.config import config_to_toml

    (out / "config.toml").write_text(
        config_to_toml(_tiny(tmp_path, steps=5000), scenario_file="scenario.toml")
    )
    (out / "scenario.toml").write_text(TWO_ROOMS)
    results = run_experiment(_tiny(tmp_path), out, LocalExecutor(1))  # nothing to lose
    assert {r.steps for r in results} == {3000}


# ---- the environment's API ----------------------------------------------------------------------


@pytest.mark.parametrize(
    "action", [None, float("nan"), np.array([3]), "a", True, 3.0, 13, -1, [1]],
    ids=["None", "nan", "array-1", "str", "bool", "float", "too-big", "negative", "list"],
)  # fmt: skip
def test_a_bad_action_is_a_config_error_naming_the_action(action):
    env = ForagingEnv()
    env.reset(seed=0)
    with pytest.raises(ConfigError) as err:
        env.step(action)
    assert err.value.field == "action" and "[0, 13)" in str(err.value)


def test_numpy_integer_actions_work():
    env = ForagingEnv()
    env.reset(seed=0)
    for action in (np.int64(3), np.int8(3), np.array(3), np.uint16(3), 3):
        env.step(action)


@pytest.mark.parametrize(
    "options, field",
    [
        ({"food": ["a", "b"]}, "options.food[0]"),
        ({"food": [5.0, None]}, "options.food[1]"),
        ({"food": [np.nan, 5.0]}, "options.food[0]"),
        ({"food": [40.0, 5.0]}, "food"),
        ({"food": [[1.0, 2.0], [3.0, 4.0]]}, "options.food"),
        ({"state": {"x": 5.0, "y": float("inf")}}, "options.state.y"),
        ({"state": {"x": True, "y": 5.0}}, "options.state.x"),
        ({"state": {"x": 5.0, "y": 0.2}}, "state"),
        ({"state": [5.0, 5.0]}, "options.state"),
    ],
)
def test_a_failed_reset_leaves_the_env_as_it_was(options, field):
    env = ForagingEnv()
    env.reset(seed=0)
    for a in range(20):
        env.step(a % 13)
    state, food, rng = env.sim.state, env.task.food, env.np_random.bit_generator.state
    with pytest.raises(ConfigError) as err:
        env.reset(seed=7, options=options)
    assert err.value.field == field
    assert env.sim.state == state and env.task.food == food
    assert env.np_random.bit_generator.state == rng


def test_numpy_integer_and_float32_positions_both_work():
    env = ForagingEnv()
    _, info = env.reset(options={"state": {"x": np.int64(5), "y": np.float32(5.0)}})
    assert (info["state"]["x"], info["state"]["y"]) == (5.0, 5.0)
    _, info = env.reset(options={"food": [np.int32(15), np.float32(5.0)]})
    assert info["food"] == (15.0, 5.0)


def test_bad_env_construction_is_a_config_error():
    with pytest.raises(ScenarioError, match="nowhere"):
        ForagingEnv("nowhere")
    with pytest.raises(ConfigError, match="backend"):
        ForagingEnv(backend="bullet")
    with pytest.raises(ConfigError, match="render_mode"):
        ForagingEnv(render_mode="human")


# ---- observations and rewards an agent refuses (memory safety) ---------------------------------

_KINDS = ("primitive", "doorway", "acquire", "acquire-paper", "scripted")
_BAD_OBSERVATIONS = {
    "nan": lambda ok: np.where(np.arange(ok.size) == 3, np.nan, ok),
    "inf": lambda ok: np.where(np.arange(ok.size) == 0, np.inf, ok),
    "minus-inf": lambda ok: np.where(np.arange(ok.size) == 6, -np.inf, ok),
    "huge": lambda ok: np.where(np.arange(ok.size) == 5, 1e300, ok),
    "huge-room": lambda ok: np.where(np.arange(ok.size) == 18, 4e18, ok),
    "short": lambda ok: ok[:5],
    "empty": lambda ok: ok[:0],
    "long": lambda ok: np.append(ok, 1.0),
    "matrix": lambda ok: np.stack([ok, ok]),
    "text": lambda ok: "sonar",
    "none": lambda ok: None,
}


def _twins(kind: str):
    """Two agents of ``kind`` started alike, and a valid observation."""
    from acquire_pymunk.experiments.runner import make_agent

    env = ap.ForagingEnv("two_rooms", backend="analytic")
    obs, _ = env.reset(seed=0)
    agents = []
    for _ in range(2):
        agent = make_agent(kind, env)
        agent.seed(np.random.SeedSequence(4))
        agent.start(obs)
        agents.append(agent)
    return env, obs, agents


@pytest.mark.parametrize("kind", _KINDS)
def test_every_kind_refuses_bad_observations_and_is_unchanged_by_them(kind):
    """NaN, ±inf, huge and wrong-shaped observations are a ConfigError, never a crash or a
    write out of an array; the agent then runs exactly as its twin that never saw them."""
    env, obs, (hit, twin) = _twins(kind)
    actions = []
    for step in range(300):
        obs, reward = env.advance(actions[-1] if actions else 0)
        if step % 30 == 0:
            for name, make in _BAD_OBSERVATIONS.items():
                with pytest.raises(ConfigError, match="observation"):
                    hit.step(0.0, make(obs.copy()))
                    pytest.fail(f"{name} was accepted")
            with pytest.raises(ConfigError, match="reward"):
                hit.step(float("nan"), obs)
        a, b = hit.step(reward, obs), twin.step(reward, obs)
        assert a == b
        actions.append(a)
    if hasattr(hit, "q"):
        np.testing.assert_array_equal(hit.q._w, twin.q._w)


@pytest.mark.parametrize("kind", _KINDS)
def test_a_step_before_start_is_refused(kind):
    from acquire_pymunk.experiments.runner import make_agent

    env = ap.ForagingEnv("two_rooms", backend="analytic")
    obs, _ = env.reset(seed=0)
    agent = make_agent(kind, env)
    with pytest.raises(ConfigError, match="start"):  # the scripted controller too: as every kind
        agent.step(0.0, obs)


@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_fuzzed_observations_never_crash_an_agent(data):
    """Any float64 vector (specials included) of any length is accepted or refused with a
    ConfigError; accepted ones give a valid action."""
    _, _, (agent, _) = _cached_twins("acquire")
    n = data.draw(st.sampled_from([22, 22, 22, 21, 23, 0]), label="length")
    values = data.draw(
        st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=n,
                 max_size=n),
        label="values",
    )  # fmt: skip
    try:
        action = agent.step(0.0, np.array(values, dtype=np.float64))
    except ConfigError:
        return
    assert 0 <= action < 13


_TWINS: dict = {}


def _cached_twins(kind: str):
    if kind not in _TWINS:
        _TWINS[kind] = _twins(kind)
    return _TWINS[kind]


# ---- one writer per folder; a folder is data, never instructions ------------------------------


def test_a_second_writer_is_refused_and_plot_says_the_folder_is_being_written(tmp_path, capsys):
    from acquire_pymunk.experiments.folder import writer_lock

    out = tmp_path / "exp"
    run_experiment(_tiny(tmp_path), out, LocalExecutor(1))
    before = files_under(out)
    with writer_lock(out):  # another run, holding the folder
        assert exit_code(["run", "--agent", "primitive", "scripted", *TINY, "--out", str(out)]) == 2
        assert exit_code(["plot", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"is being written by another run (pid {os.getpid()})" in err.splitlines()[0]
    assert "note: " in err.splitlines()[1] and "being written" in err.splitlines()[1]
    assert {k: v for k, v in files_under(out).items() if k in before}.keys() == before.keys()
    assert exit_code(["run", "--agent", "primitive", "scripted", *TINY, "--out", str(out)]) == 0


def test_a_killed_writer_leaves_no_stuck_lock(tmp_path):
    out = tmp_path / "exp"
    code = (
        "import os, sys\n"
        "from acquire_pymunk.experiments.folder import writer_lock\n"
        f"with writer_lock({str(out)!r}):\n"
        "    os.kill(os.getpid(), 9)\n"
    )
    subprocess.run([sys.executable, "-c", code], timeout=60)
    assert (out / ".lock").exists()  # left behind, but no process holds it
    assert run_experiment(_tiny(tmp_path), out, LocalExecutor(1))
    assert not (out / ".lock").exists()  # a writer that ends takes its lock file with it


def test_links_in_a_folder_are_never_written_through(tmp_path, capsys):
    out = tmp_path / "exp"
    run_experiment(_tiny(tmp_path), out, LocalExecutor(1))
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    figure = out / "fig2_left_subgoals.png"
    figure.symlink_to(victim)
    assert exit_code(["plot", str(out)]) == 0
    assert victim.read_text() == "keep me" and not figure.is_symlink()  # the link was replaced
    elsewhere = tmp_path / "elsewhere"
    shutil.move(out / "runs", elsewhere)
    (out / "runs").symlink_to(elsewhere)
    before = files_under(elsewhere)
    assert exit_code(["run", "--agent", "primitive", "scripted", *TINY, "--out", str(out)]) == 2
    assert exit_code(["run", "--agent", "primitive", "scripted", *TINY, "--force", "--out",
                      str(out)]) == 2  # fmt: skip
    assert exit_code(["plot", str(out)]) == 2
    assert "is a symbolic link" in capsys.readouterr().err
    assert files_under(elsewhere) == before


@pytest.mark.parametrize(
    "world",
    ['"/etc/passwd"', '"../../../../etc/passwd"', '"four_rooms"', '"two_rooms"'],
    ids=["absolute", "relative", "bundled-name", "other-name"],
)
def test_a_folder_names_no_world_but_its_own(world, tmp_path, capsys):
    out = tmp_path / "exp"
    run_experiment(_tiny(tmp_path), out, LocalExecutor(1))
    cfg = out / "config.toml"
    cfg.write_text(cfg.read_text().replace('scenario = "scenario.toml"', f"scenario = {world}"))
    assert exit_code(["plot", str(out)]) == 2
    err = capsys.readouterr().err
    assert "world is the scenario.toml beside its config" in err and "Traceback" not in err


def test_a_folder_without_its_world_is_refused(tmp_path, capsys):
    out = tmp_path / "exp"
    run_experiment(_tiny(tmp_path), out, LocalExecutor(1))
    (out / "scenario.toml").unlink()
    (tmp_path / "scenario.toml").write_text(TWO_ROOMS)  # one in the current directory is no help
    assert exit_code(["plot", str(out)]) == 2
    assert "the folder has no world" in capsys.readouterr().err


def test_the_reproduce_line_is_shell_quoted(tmp_path):
    import shlex

    out = tmp_path / "with space; rm -rf x"
    run_experiment(_tiny(tmp_path), out, LocalExecutor(1))
    from acquire_pymunk.experiments.report import write_report

    text = write_report(out).read_text()
    line = next(ln for ln in text.splitlines() if ln.startswith("acquire-pymunk run --config"))
    assert shlex.split(line)[-1] == str(out) and shlex.split(line)[3] == str(out / "config.toml")


# ---- parsers: any depth, size or encoding is one line -----------------------------------------

_DEEP = "a = " + "[" * 5000 + "]" * 5000 + "\n"


@pytest.mark.parametrize(
    "make, needle",
    [
        (lambda: _DEEP, "nested too deeply"),
        (lambda: TWO_ROOMS.replace("width = 3.0", "width = " + "9" * 400), "doors[0].width"),
        (lambda: b'name = "\xff"\n', "not UTF-8"),
        (lambda: TWO_ROOMS.replace('name = "two_rooms"', 'name = "two\\u0007rooms"'), "control"),
        (lambda: TWO_ROOMS.replace('description = "', 'description = "x\\n'), "control"),
    ],
    ids=["deep", "huge-integer", "not-utf8", "control-in-name", "control-in-description"],
)
def test_a_bad_scenario_of_any_depth_size_or_encoding_is_one_line(make, needle, tmp_path, capsys):
    path = tmp_path / "w.toml"
    data = make()
    (path.write_bytes if isinstance(data, bytes) else path.write_text)(data)
    assert exit_code(["scenario", "show", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and len(err) < 400


def test_a_bad_agent_file_or_config_of_any_depth_is_one_line(tmp_path, capsys):
    agent = tmp_path / "deep.toml"
    agent.write_text('agent = "acquire"\n' + _DEEP)
    assert exit_code(["run", "--agent", str(agent), "--out", str(tmp_path / "x")]) == 2
    out = tmp_path / "exp"
    run_experiment(_tiny(tmp_path), out, LocalExecutor(1))
    (out / "config.toml").write_text(_DEEP)
    assert exit_code(["plot", str(out)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 2 and all("nested too deeply" in line for line in lines)
    assert not (tmp_path / "x").exists()


def test_control_characters_are_refused_before_anything_is_written(tmp_path, capsys):
    out = tmp_path / "w.toml"
    assert exit_code(["scenario", "new", "--rooms", "3", "--name", "a\nb", "-o", str(out)]) == 2
    agent = tmp_path / "a.toml"
    agent.write_text('agent = "primitive"\ndescription = "tab\\there"\n')
    assert exit_code(["run", "--agent", str(agent), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.count("control characters") == 2
    assert not out.exists() and not (tmp_path / "x").exists()


def test_reset_options_beyond_any_float_are_a_config_error():
    env = ForagingEnv()
    for options in ({"state": {"x": 10**400, "y": 1.0}}, {"food": [10**400, 1.0]}):
        with pytest.raises(ConfigError, match="must be finite"):
            env.reset(seed=0, options=options)


# ---- processes: workers die with their parent; a dead worker is one line ----------------------


def _workers_of(pid: int) -> list[int]:
    """The processes whose command line says they are pool workers of ``pid``'s experiment."""
    found = []
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit() and int(proc.name) != pid:
            try:
                cmd = (proc / "cmdline").read_bytes()
                status = (proc / "status").read_text()
            except OSError:
                continue
            if b"multiprocessing" in cmd and f"PPid:\t{pid}" in status:
                found.append(int(proc.name))
    return found


def _alive(pids: list[int]) -> list[int]:
    alive = []
    for p in pids:
        try:
            state = Path(f"/proc/{p}/status").read_text()
        except OSError:
            continue
        if "State:\tZ" not in state:
            alive.append(p)
    return alive


def _start_experiment(out: Path) -> subprocess.Popen:
    args = ["run", "--agent", "primitive", "scripted", "--runs", "8", "--steps", "40000",
            "--workers", "2", "--no-plot", "--out", str(out)]  # fmt: skip
    proc = subprocess.Popen([sys.executable, "-m", "acquire_pymunk.cli", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    deadline = time.monotonic() + 120
    while not glob.glob(str(out / "runs" / "*.npz")) and time.monotonic() < deadline:
        time.sleep(0.05)
    return proc


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs Linux's /proc")
@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGTERM, signal.SIGHUP],
                         ids=["SIGKILL", "SIGTERM", "SIGHUP"])  # fmt: skip
def test_the_workers_die_with_their_parent(signum, tmp_path):
    out = tmp_path / "exp"
    proc = _start_experiment(out)
    family = _workers_of(proc.pid)  # the pool's workers (and multiprocessing's resource tracker)
    assert len(family) >= 2, "no worker processes found"
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=30)
    deadline = time.monotonic() + 10
    while _alive(family) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _alive(family), f"workers outlived their parent: {_alive(family)}"
    if signum != signal.SIGKILL:
        assert proc.returncode == 128 + signum
        assert err.strip().startswith(f"interrupted by {signal.Signals(signum).name}: ")


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs Linux's /proc")
def test_a_killed_worker_is_one_line_naming_the_runs_and_the_finished_ones_are_kept(tmp_path):
    out = tmp_path / "exp"
    proc = _start_experiment(out)
    workers = [
        w for w in _workers_of(proc.pid) if b"spawn_main" in Path(f"/proc/{w}/cmdline").read_bytes()
    ]
    assert workers, "no worker processes found"
    os.kill(workers[0], signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1 and err.count("\n") == 1, err[-1500:]
    assert "a worker process died" in err and "primitive-" in err and "Traceback" not in err
    kept = len(list((out / "runs").glob("*.npz")))
    assert kept >= 1
    done = subprocess.run([sys.executable, "-m", "acquire_pymunk.cli", "run", "--agent",
                           "primitive", "scripted", "--runs", "8", "--steps", "40000",
                           "--workers", "2", "--no-plot", "--out", str(out)],
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr[-1500:]
    assert len(list((out / "runs").glob("*.npz"))) == 16


# ---- Dask: no workers, schemes this install cannot use ----------------------------------------


def test_a_scheduler_with_no_workers_says_so_within_the_connect_timeout(tmp_path, capsys):
    pytest.importorskip("distributed", reason="the Dask extra is not installed")
    dask = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")
    if dask is None:
        pytest.skip("the dask command is not installed: pip install 'acquire_pymunk[dask]'")
    port = _free_port()
    scheduler = subprocess.Popen(
        [dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    try:
        address = f"tcp://127.0.0.1:{port}"
        for _ in range(100):  # until it listens
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.1)
        t0 = time.monotonic()
        code = exit_code(["run", "--agent", "scripted", "--scheduler", address,
                          "--connect-timeout", "3", "--out", str(tmp_path / "x")])  # fmt: skip
        assert time.monotonic() - t0 < 15
    finally:
        os.killpg(scheduler.pid, signal.SIGTERM)
        scheduler.wait(timeout=20)
    err = capsys.readouterr().err
    assert code == 2 and "has no workers (none joined within 3 s)" in err
    assert err.count("\n") == 1 and not (tmp_path / "x").exists()


@pytest.mark.parametrize(
    "address", ["inproc://127.0.0.1/1/2", "tls://127.0.0.1:1", "ucx://127.0.0.1:1"]
)
def test_a_scheduler_scheme_this_install_cannot_use_is_one_line(address, tmp_path, capsys):
    pytest.importorskip("distributed", reason="the Dask extra is not installed")
    code = exit_code(["run", "--agent", "scripted", "--scheduler", address, "--connect-timeout",
                      "2", "--out", str(tmp_path / "x")])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("error: --scheduler")
    assert "Traceback" not in err and not (tmp_path / "x").exists()


# ---- the kernels' cache: none writable, or damaged ---------------------------------------------

_TINY_KERNEL = (
    "import numpy as np\n"
    "from acquire_pymunk.learning.kernels import choice\n"
    "from acquire_pymunk.learning.rng import RandomStream\n"
    "s = RandomStream(3); s.reserve()\n"
    "print(choice.greedy(np.ones(3), 3, s.raw, s.state, np.zeros(3, dtype=np.int64)))\n"
)


def _python(code: str, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          timeout=300)  # fmt: skip


def test_no_writable_cache_compiles_in_memory_and_says_so_once(tmp_path):
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("HOME", "XDG_CACHE_HOME", "NUMBA_CACHE_DIR", "ACQUIRE_PYMUNK_CACHE_DIR")
    }
    for extra in ({}, {"ACQUIRE_PYMUNK_CACHE_DIR": "/proc/no-such-place"}):
        done = _python(_TINY_KERNEL, {**env, **extra})
        assert done.returncode == 0, done.stderr[-1500:]
        assert done.stderr.count("compiling them in memory") == 1
    # a run's workers inherit that it was said: they do not say it again
    done = _python(_TINY_KERNEL, {**env, "ACQUIRE_PYMUNK_NO_CACHE_WARNED": "1"})
    assert done.returncode == 0 and "compiling them in memory" not in done.stderr
    done = subprocess.run([sys.executable, "-m", "acquire_pymunk.cli", "--help"],
                          env=env, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode == 0 and "usage: acquire-pymunk" in done.stdout


def _damage_inside(path: Path) -> None:
    """Every byte but the first and the last flipped (it still looks like a pickle's ends)."""
    data = bytearray(path.read_bytes())
    data[1:-1] = bytes(b ^ 0x5A for b in data[1:-1])
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("how", ["empty-and-garbage", "inside"])
def test_a_damaged_cache_is_rebuilt_not_fatal(how, tmp_path):
    cache = tmp_path / "cache"
    env = {**os.environ, "ACQUIRE_PYMUNK_CACHE_DIR": str(cache)}
    assert _python(_TINY_KERNEL, env).returncode == 0
    files = sorted(cache.rglob("*.nb*"))
    assert files
    if how == "inside":
        for f in files:
            _damage_inside(f)
    else:
        files[0].write_bytes(b"")
        files[-1].write_bytes(os.urandom(200))
    for _ in range(2):  # rebuilt once, then loaded as usual
        done = _python(_TINY_KERNEL, env)
        assert done.returncode == 0, done.stderr[-1500:]
    assert all(f.stat().st_size > 2 for f in cache.rglob("*.nb*"))
