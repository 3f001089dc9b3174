"""Food that moves: the schedule, its file format, and the step on every backend."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from acquire_pymunk import ForagingEnv, ScenarioError, load_scenario, n_room_scenario
from acquire_pymunk.backends import AnalyticSimulator
from acquire_pymunk.cli import main
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.saving import load_env, save_env
from acquire_pymunk.scenario import (
    FoodPhase,
    FoodSpec,
    bundled_scenario_dir,
    food_schedule,
    scenario_to_toml,
)
from acquire_pymunk.task import ForagingTask
from acquire_pymunk.validate import ValidationReport, compare_backends


@pytest.mark.parametrize("n", [3, 4, 5, 9])
def test_a_schedule_visits_every_pair_once_and_moves_away_where_it_can(n):
    rooms = "ABCDEFGHI"[:n]
    phases = food_schedule(rooms, 7, first="B")
    pairs = [frozenset(p.rooms) for p in phases]
    assert len(pairs) == len(set(pairs)) == n * (n - 1) // 2
    assert "B" in phases[0].rooms and all(p.steps == 7 for p in phases)
    for k in range(1, len(pairs)):
        if pairs[k] & pairs[k - 1]:  # shares a room only when every disjoint pair is used
            unused = {frozenset(q) for q in itertools.combinations(rooms, 2)} - set(pairs[:k])
            assert all(q & pairs[k - 1] for q in unused)


def test_phases_are_checked_at_construction():
    with pytest.raises(ConfigError, match=r"steps = 0: must lie in \[1"):
        FoodPhase(0, ("A", "B"))
    with pytest.raises(ConfigError, match="two rooms at least"):
        FoodPhase(10, ("A",))
    with pytest.raises(ConfigError, match="names a room twice"):
        FoodPhase(10, ("A", "A"))
    with pytest.raises(ConfigError, match="not both"):
        FoodSpec(rooms=("A", "B"), phases=(FoodPhase(10, ("A", "B")),))
    assert FoodSpec(phases=[FoodPhase(10, ["A", "B"])]).phases == (FoodPhase(10, ("A", "B")),)


def _moving_file(tmp_path, old: str, new: str):
    text = (bundled_scenario_dir() / "four_rooms_moving.toml").read_text()
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize(
    "old,new,field,text",
    [
        ("steps = 250000", "steps = 0", "food.phases[0].steps", "must lie in"),
        ("steps = 250000", "step = 250000", "food.phases[0].step", "unknown key"),
        ('0\nrooms = ["C", "D"]', '0\nrooms = ["C", "Z"]', "food.phases[1].rooms", "unknown room"),
        ('0\nrooms = ["A", "B"]', '0\nrooms = ["C", "D"]', "food.start", "first phase"),
        ("[[food.phases]]\nsteps = 250000\n", "[[food.phases]]\n", "food.phases[0]", "missing"),
        ("[food]\n", '[food]\nrooms = ["A", "B"]\n', "food.phases", "not both"),
    ],
)
def test_a_bad_schedule_names_file_field_and_value(tmp_path, old, new, field, text):
    path = _moving_file(tmp_path, old, new)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert err.value.field == field and str(path) in str(err.value) and text in str(err.value)


def test_the_bundled_moving_worlds_are_the_generators_and_round_trip(tmp_path):
    for name, n, layout in [("four_rooms_moving", 4, "grid"), ("three_rooms_moving", 3, "row"),
                            ("nine_rooms_moving", 9, "grid")]:  # fmt: skip
        s = load_scenario(name)
        assert s == n_room_scenario(n, layout, name=name, moving_food=250_000)
        assert s.food.moving and s.food.phases[0].rooms == ("A", "B")
        path = tmp_path / f"{name}.toml"
        path.write_text(scenario_to_toml(s))
        assert load_scenario(path) == s
    static = load_scenario("four_rooms")
    assert "phases" not in scenario_to_toml(static) and not static.food.moving


def test_scenario_new_writes_a_moving_world(tmp_path, capsys):
    out = tmp_path / "m.toml"
    assert main(["scenario", "new", "--rooms", "4", "--layout", "grid", "--moving-food", "100",
                 "-o", str(out)]) == 0  # fmt: skip
    s = load_scenario(out)
    assert [p.rooms for p in s.food.phases][:2] == [("A", "B"), ("C", "D")]
    assert {p.steps for p in s.food.phases} == {100}
    assert main(["scenario", "show", str(out)]) == 0
    assert "every 100 steps, cycling every 600: AB CD AC BD AD BC" in capsys.readouterr().out


def _short(name: str, steps: int, **food) -> object:
    s = load_scenario(name)
    phases = tuple(replace(p, steps=steps) for p in s.food.phases)
    return replace(s, food=replace(s.food, phases=phases, **food))


def _tasks(scenario):
    yield ForagingEnv(scenario, backend="pymunk").task
    yield ForagingEnv(scenario, backend="analytic").task
    yield ForagingTask(AnalyticSimulator(scenario, kernels=False))  # the Python step


@pytest.mark.parametrize("which", [0, 1, 2], ids=["pymunk", "analytic", "python"])
def test_the_food_moves_at_the_exact_step_and_only_within_its_phase(which):
    # Eating everywhere respawns the food every step, so each step shows where it may appear.
    s = _short("four_rooms_moving", 5, eat_radius=100.0)
    task = list(_tasks(s))[which]
    task.reset(np.random.default_rng(3))
    names = [r.name for r in s.rooms]
    seen = set()
    for t in range(1, 61):
        assert task.step(0) == 1.0
        phase = (t // 5) % 6
        assert task.phase == phase, t
        assert names[task.food_room] in s.food.phases[phase].rooms
        assert task.food_room != task.room
        seen.add((phase, task.food_room))
    # The robot stays in A, so the food takes every room of each phase but A.
    rooms = {names.index(r) for r in "ABCD"}
    assert seen == {(k, r) for k, p in enumerate(s.food.phases) for r in rooms
                    if names[r] in p.rooms and r != 0}  # fmt: skip


def test_a_change_moves_the_food_and_the_backends_agree():
    s = _short("nine_rooms_moving", 40)
    runs = []
    for task in _tasks(s):
        task.reset(np.random.default_rng(5))
        actions = np.random.default_rng(6).integers(0, 13, size=2000)
        runs.append([(task.step(int(a)), task.food, task.phase) for a in actions])
    assert runs[0] == runs[1] == runs[2]
    foods = [f for _, f, _ in runs[0]]
    assert len(set(foods)) == 9 and {p for *_, p in runs[0]} == set(range(36))
    report = compare_backends(s, rollouts=1, steps=500)
    assert report.food_mismatches == 0 and report.ok
    assert compare_backends("four_rooms", rollouts=1, steps=50).food_mismatches is None
    assert not replace(report, food_mismatches=1).ok


def test_the_phase_saves_and_loads_with_the_env(tmp_path):
    env = ForagingEnv(_short("four_rooms_moving", 7), backend="pymunk")
    env.reset(seed=2)
    for _ in range(17):
        env.step(6)
    path = save_env(env, tmp_path / "env.npz")
    back = load_env(path)
    assert back.task.phase == env.task.phase == 2
    for _ in range(40):
        a, b = env.step(3), back.step(3)
        assert a[1:4] == b[1:4] and a[4]["phase"] == b[4]["phase"] and a[4]["food"] == b[4]["food"]


def test_a_saved_phase_out_of_range_is_refused(tmp_path):
    env = ForagingEnv(_short("four_rooms_moving", 7), backend="analytic")
    env.reset(seed=2)
    from acquire_pymunk import _world as W

    env.task.world.ints[W.W_PHASE] = 6
    path = save_env(env, tmp_path / "env.npz")
    with pytest.raises(ConfigError, match="out of range"):
        load_env(path)


def test_the_info_names_the_phase():
    env = ForagingEnv(_short("three_rooms_moving", 3))
    _, info = env.reset(seed=0)
    assert info["phase"] == 0
    for _ in range(3):
        *_, info = env.step(0)
    assert info["phase"] == 1
    assert ValidationReport.header().endswith("food")


def test_the_moving_twins_are_their_static_worlds_but_for_the_food():
    from tests.conftest import TWINS

    for moving, static in TWINS.items():
        a, b = load_scenario(moving), load_scenario(static)
        assert a.food.moving and not b.food.moving
        assert replace(a, name=b.name, description=b.description, food=b.food) == b
