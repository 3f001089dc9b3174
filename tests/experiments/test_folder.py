"""Trustworthy experiment folders: --set, the folder's own world, provenance, CSVs, statistics."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import numpy as np
import pytest

from acquire_pymunk import ConfigError, load_scenario
from acquire_pymunk.cli import build_parser, main
from acquire_pymunk.discovery.inverse import subgoal_doorways
from acquire_pymunk.experiments import ExperimentConfig, LocalExecutor, load_results, run_experiment
from acquire_pymunk.experiments.provenance import PROVENANCE_KEYS
from acquire_pymunk.experiments.report import write_report
from acquire_pymunk.experiments.results import CURVES_COLUMNS, RUNS_COLUMNS
from acquire_pymunk.experiments.stats import compare, iqm, mean_ci, summarise
from acquire_pymunk.scenario import bundled_scenario_dir

TINY = ["--runs", "2", "--steps", "3000", "--curve-stride", "500", "--workers", "1"]


def exit_code(argv: list[str]) -> int:
    """What the command exits with, whether main returns it or argparse exits."""
    try:
        return main(argv)
    except SystemExit as done:
        return int(done.code or 0)


def _config_of(out: Path) -> str:
    return (out / "config.toml").read_text()


# ---- --set --------------------------------------------------------------------------------------


def test_repeated_set_flags_accumulate(tmp_path):
    out = tmp_path / "x"
    argv = ["run", "--agent", "acquire", *TINY, "--no-plot", "--out", str(out)]
    assert main([*argv, "--set", "alpha=0.1", "--set", "epsilon=0.2", "max_macros=5"]) == 0
    text = _config_of(out)
    assert "alpha = 0.1\n" in text and "epsilon = 0.2\n" in text and "max_macros = 5\n" in text


def test_a_parameter_no_agent_has_is_refused(tmp_path, capsys):
    out = tmp_path / "x"
    argv = ["run", "--agent", "primitive", "scripted", *TINY, "--out", str(out)]
    assert exit_code([*argv, "--set", "max_macros=5"]) == 2
    assert "no agent here has discovery parameters" in capsys.readouterr().err
    assert exit_code(["run", "--agent", "scripted", *TINY, "--out", str(out), "--set",
                      "alpha=0.1"]) == 2  # fmt: skip
    assert not out.exists()


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--set"], "expected at least one argument"),
        (["--set", "alpha=0.1", "alpha=0.2"], "--set alpha = '0.2': is given twice"),
        (["--set", "alpha=0.1", "--set", "alpha=0.1"], "is given twice"),
        (["--filter", "paper", "--set", "filter=auto"], "contradicts --filter paper"),
        (["--set", "=3"], "must be KEY=VALUE"),
    ],
    ids=["bare", "twice-in-one", "twice-in-two", "flag-contradiction", "no-key"],
)
def test_bad_set_flags_are_one_line_errors_and_write_nothing(tmp_path, capsys, extra, message):
    out = tmp_path / "x"
    code = exit_code(["run", "--agent", "scripted", *TINY, "--out", str(out), *extra])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and err.startswith("error: ") and err.count("\n") == 1
    assert not out.exists()


def test_a_filter_flag_and_an_agreeing_set_are_accepted(tmp_path):
    out = tmp_path / "x"
    argv = ["run", "--agent", "acquire", *TINY, "--no-plot", "--out", str(out)]
    assert main([*argv, "--filter", "auto", "--set", "filter=auto"]) == 0
    assert 'filter = "auto"' in _config_of(out)


# ---- the folder's own world ---------------------------------------------------------------------


def test_the_folder_keeps_its_world_and_refuses_an_edited_one(tmp_path, monkeypatch):
    work, elsewhere = tmp_path / "work", tmp_path / "elsewhere"
    work.mkdir(), elsewhere.mkdir()
    world = work / "world.toml"
    world.write_text((bundled_scenario_dir() / "two_rooms.toml").read_text())
    monkeypatch.chdir(work)
    argv = ["run", "--agent", "scripted", *TINY, "--scenario", "world.toml", "--out", "exp"]
    assert main([*argv, "--no-plot"]) == 0
    stored = work / "exp" / "scenario.toml"
    assert load_scenario(stored) == load_scenario(world)
    assert 'scenario = "scenario.toml"' in _config_of(work / "exp")

    world.write_text(world.read_text().replace("start = [5.0, 5.0]", "start = [15.0, 5.0]"))
    with pytest.raises(ConfigError, match="differs from the world this experiment ran on"):
        run_experiment(
            ExperimentConfig(scenario="world.toml", agents=("scripted",), runs=2, steps=3000,
                             curve_stride=500),
            "exp",
            LocalExecutor(1),
        )  # fmt: skip
    assert load_scenario(stored).food.start == (5.0, 5.0)  # nothing was overwritten

    world.unlink()  # the folder no longer needs the original file, nor this directory
    monkeypatch.chdir(elsewhere)
    assert main(["plot", str(Path("..") / "work" / "exp")]) == 0
    for name in ("report.md", "runs.csv", "curves.csv", "fig2_left_subgoals.png"):
        assert (work / "exp" / name).exists()

    monkeypatch.chdir(work)
    world.write_text(stored.read_text().replace("start = [5.0, 5.0]", "start = [15.0, 5.0]"))
    assert main([*argv, "--no-plot", "--force"]) == 0  # --force starts afresh on the new world
    assert load_scenario(stored).food.start == (15.0, 5.0)


def test_the_same_world_given_by_path_or_name_continues_the_experiment(tmp_path):
    cfg = ExperimentConfig(agents=("scripted",), runs=1, steps=3000, curve_stride=500)
    run_experiment(cfg, tmp_path, LocalExecutor(1))
    by_path = ExperimentConfig(
        scenario=str(bundled_scenario_dir() / "two_rooms.toml"),
        agents=("scripted",), runs=2, steps=3000, curve_stride=500,
    )  # fmt: skip
    with pytest.raises(ConfigError, match=r"config\.toml differs: "):
        run_experiment(by_path, tmp_path, LocalExecutor(1))  # runs differ: another experiment
    results = run_experiment(
        ExperimentConfig(scenario=by_path.scenario, agents=("scripted",), runs=1, steps=3000,
                         curve_stride=500),
        tmp_path,
        LocalExecutor(1),
    )  # fmt: skip
    assert len(results) == 1


# ---- provenance ---------------------------------------------------------------------------------


def test_provenance_records_code_dependencies_and_command_line(tmp_path):
    out = tmp_path / "x"
    argv = ["run", "--agent", "scripted", *TINY, "--no-plot", "--out", str(out)]
    assert main(argv) == 0
    prov = json.loads((out / "provenance.json").read_text())
    assert set(PROVENANCE_KEYS) <= set(prov)
    assert prov["command_line"] == ["acquire-pymunk", *argv]
    assert prov["runs_finished"] == ["scripted-0", "scripted-1"]
    import numpy

    assert prov["numpy"] == numpy.__version__ and prov["python"].count(".") == 2
    in_checkout = (Path(__file__).resolve().parents[2] / ".git").exists()
    if in_checkout:
        assert prov["git_commit"] is not None and len(prov["git_commit"]) == 40
    # a second invocation keeps the first as history
    assert main([*argv[:-2], "--agent", "primitive", "--out", str(out)]) == 0
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["runs_finished"] == ["primitive-0", "primitive-1"]
    assert [h["runs_finished"] for h in prov["history"]] == [["scripted-0", "scripted-1"]]


# ---- tables -------------------------------------------------------------------------------------


def test_csv_tables_match_summary_json(tmp_path):
    cfg = ExperimentConfig(agents=("doorway", "scripted"), runs=2, steps=4000, curve_stride=500)
    run_experiment(cfg, tmp_path, LocalExecutor(1))
    summary = json.loads((tmp_path / "summary.json").read_text())["runs"]
    with open(tmp_path / "runs.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == RUNS_COLUMNS and len(rows) == len(summary) == 4
    for row, run in zip(rows, summary, strict=True):
        assert (row["agent"], int(row["run"]), int(row["seed"])) == (
            run["agent"], run["run"], run["seed"],
        )  # fmt: skip
        assert float(row["total_reward"]) == run["total_reward"]
        assert float(row["reward_per_10k_last_10pct"]) == run["reward_per_10k_last_10pct"]
        assert int(row["macros"]) == len(run["macros"])
        assert int(row["macros_near_doorway"]) == sum(m["near_doorway"] for m in run["macros"])
        assert int(row["doorways_with_subgoal"]) == run["doorways_with_subgoal"]
        assert float(row["seconds"]) == run["seconds"]
    with open(tmp_path / "curves.csv", newline="") as f:
        curves = list(csv.DictReader(f))
    assert tuple(curves[0]) == CURVES_COLUMNS and len(curves) == 4 * 8
    results = {r.name: r for r in load_results(tmp_path)}
    for row in curves:
        r = results[f"{row['agent']}-{row['run']}"]
        i = int(row["step"]) // r.curve_stride - 1
        assert int(row["cumulative_reward"]) == r.curve[i]
    last = [row for row in curves if int(row["step"]) == 4000]
    assert sorted(int(row["cumulative_reward"]) for row in last) == sorted(
        int(run["total_reward"]) for run in summary
    )


# ---- statistics ---------------------------------------------------------------------------------


def test_bootstrap_ci_of_the_mean_on_known_data():
    x = np.arange(1.0, 101.0)  # mean 50.5, s.e. 2.901: the normal interval is [44.81, 56.19]
    lo, hi = mean_ci(x, np.random.SeedSequence(0))
    assert lo == pytest.approx(44.81, abs=0.4) and hi == pytest.approx(56.19, abs=0.4)
    assert mean_ci(x, np.random.SeedSequence(0)) == (lo, hi)  # seeded: reproducible
    assert mean_ci(np.full(5, 7.0), np.random.SeedSequence(0)) == (7.0, 7.0)
    assert mean_ci(np.array([3.0]), np.random.SeedSequence(0)) == (3.0, 3.0)


def test_iqm_probability_of_improvement_and_paired_difference():
    assert iqm(np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 1000.0])) == pytest.approx(3.5)
    c = compare(np.array([1.0, 2.0, 3.0]), np.array([2.0, 3.0, 4.0]), np.random.SeedSequence(0))
    assert c.difference == 1.0
    assert c.p_improvement == pytest.approx(7 / 9)  # 6 wins and 2 ties of 9 pairs
    assert 0.0 < c.welch_p < 1.0 and 0.0 < c.mannwhitney_p <= 1.0
    a = np.array([10.0, 20.0, 30.0, 40.0])
    paired = compare(a, a + 5.0, np.random.SeedSequence(0), paired=True)
    assert paired.ci == (5.0, 5.0)  # the same seed's runs differ by exactly 5
    unpaired = compare(a, a + 5.0, np.random.SeedSequence(0), paired=False)
    assert unpaired.ci[0] < 5.0 < unpaired.ci[1]
    s = summarise(np.array([1.0, 2.0, 3.0, 4.0, 100.0]), np.random.SeedSequence(1))
    assert (s.n, s.mean, s.iqm) == (5, 22.0, 3.0) and s.ci[0] < s.mean < s.ci[1]


def test_the_report_has_cis_and_pairwise_tests_and_is_reproducible(tmp_path):
    cfg = ExperimentConfig(agents=("primitive", "scripted"), runs=3, steps=3000, curve_stride=500)
    run_experiment(cfg, tmp_path, LocalExecutor(1))
    text = write_report(tmp_path).read_text()
    assert "total reward: mean [95% CI]" in text and "| IQM |" in text
    assert "| scripted vs primitive |" in text and "Welch t-test p" in text
    assert "P(B > A)" in text and "acquire_pymunk 0." in text
    assert write_report(tmp_path).read_text() == text


# ---- near a doorway -----------------------------------------------------------------------------


def test_a_subgoal_with_two_places_is_near_both_doors():
    four = load_scenario("four_rooms")
    x0, y0, x1, y1 = four.bounds
    hist = np.zeros((int(y1 - y0), int(x1 - x0)), dtype=np.int32)
    centres = [d.center for d in four.doors]
    (ax, ay), (bx, by) = centres[0], centres[1]
    hist[int(ay) - 1 : int(ay) + 1, int(ax) - 1 : int(ax) + 1] = 50
    hist[int(by) - 1 : int(by) + 1, int(bx) - 1 : int(bx) + 1] = 40
    assert subgoal_doorways(four, hist) == (0, 1)
    # the centroid of both places lies between the doors, near neither: the old rule said none
    mid = ((ax + bx) / 2, (ay + by) / 2)
    assert min(np.hypot(mid[0] - cx, mid[1] - cy) for cx, cy in centres) > 2.5
    one = np.zeros_like(hist)
    one[int(mid[1]), int(mid[0])] = 20
    assert subgoal_doorways(four, one) == ()
    one[int(ay) - 1, int(ax) - 1] = 1  # a stray visit (< 10 % of the busiest tile) does not count
    assert subgoal_doorways(four, one) == ()


def test_the_doorway_agent_on_four_rooms_reports_all_four_doorways(tmp_path):
    cfg = ExperimentConfig(
        scenario="four_rooms", agents=("doorway",), runs=2, steps=100_000, curve_stride=1000
    )
    run_experiment(cfg, tmp_path, LocalExecutor(min(2, os.cpu_count() or 1)))
    summary = json.loads((tmp_path / "summary.json").read_text())["runs"]
    assert [r["doorways_with_subgoal"] for r in summary] == [4, 4]
    for r in summary:  # each room's macro is near both doors of its room
        assert [len(m["doorways"]) for m in r["macros"]] == [2, 2, 2, 2]
    text = write_report(tmp_path).read_text()
    assert "| doorway | 2 |" in text and "| 100% | 4.00 |" in text


# ---- the command line ---------------------------------------------------------------------------


def test_version_verbose_after_the_subcommand_and_defaults_in_help(capsys):
    from acquire_pymunk._version import package_version

    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == (
        f"acquire-pymunk {package_version()}"
    )
    parser = build_parser()
    assert parser.parse_args(["validate", "-v"]).verbose is True
    assert parser.parse_args(["-v", "validate"]).verbose is True
    assert parser.parse_args(["validate"]).verbose is False
    sub = parser._subparsers._group_actions[0].choices
    assert "(default: 20)" in sub["validate"].format_help()
    assert "(default: forward)" in sub["simulate"].format_help()
