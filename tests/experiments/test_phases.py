"""Food per phase and recovery, on curves whose answer is known."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from acquire_pymunk import load_scenario
from acquire_pymunk.experiments.phases import phase_spans, recovery, span_food
from acquire_pymunk.experiments.results import RunResult


def _run(curve: list[float], stride: int) -> RunResult:
    empty = np.zeros(0)
    return RunResult(
        agent="a", run=0, seed=0, steps=stride * len(curve), curve_stride=stride,
        curve=np.array(curve), total_reward=curve[-1], seconds=1.0, macro_names=[],
        macro_created_at=empty, macro_executions=empty, macro_successes=empty,
        macro_subgoal_xy=np.zeros((0, 2)), macro_dropped=empty,
        macro_histograms=np.zeros((0, 1)),
    )  # fmt: skip


def _world(steps: int):
    s = load_scenario("three_rooms_moving")
    return replace(s, food=replace(s.food, phases=tuple(replace(p, steps=steps)
                                                        for p in s.food.phases)))  # fmt: skip


def test_spans_cycle_through_the_schedule_and_stop_at_the_run_end():
    spans = phase_spans(_world(100_000), 350_000)
    assert [(s.phase, s.start, s.end) for s in spans] == [
        (0, 0, 100_000), (1, 100_000, 200_000), (2, 200_000, 300_000), (0, 300_000, 350_000)
    ]  # fmt: skip
    assert [s.label for s in spans] == ["AB, 0–100k", "AC, 100k–200k", "BC, 200k–300k",
                                        "AB, 300k–350k"]  # fmt: skip
    assert phase_spans(load_scenario("three_rooms"), 350_000) == []


def test_food_per_phase_and_recovery_are_read_off_the_curve():
    # 10 food per 50k steps, except 2 in the first 50k of each phase after the first
    per = [10, 10, 2, 10, 2, 10, 2]
    run = _run(list(np.cumsum(per)), 50_000)
    spans = phase_spans(_world(100_000), run.steps)
    assert span_food([run], spans[0]).tolist() == [20.0]
    assert [span_food([run], s)[0] for s in spans] == [20.0, 12.0, 12.0, 2.0]
    assert recovery([run], spans).tolist() == [2.0]  # the last phase is 50k: it counts
    assert recovery([run], spans, window=100_000).tolist() == [12.0]
    with pytest.raises(ValueError, match="not a point"):
        span_food([_run(list(np.cumsum(per)), 30_000)], spans[1])


def test_a_report_on_a_moving_world_has_each_phases_food(tmp_path):
    from acquire_pymunk.cli import main

    world = tmp_path / "moving.toml"
    _world(3000).save(world)
    out = tmp_path / "exp"
    assert main(["run", "--scenario", str(world), "--agent", "primitive", "--runs", "2",
                 "--steps", "9000", "--curve-stride", "1000", "--workers", "1",
                 "--out", str(out)]) == 0  # fmt: skip
    report = (out / "report.md").read_text()
    assert "| agent | AB, 0–3k | AC, 3k–6k | BC, 6k–9k | food in the first 50k" in report
    assert report.count("| primitive |") == 2 and "| – |" in report
