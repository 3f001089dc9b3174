"""Validation of the Pymunk backend against the analytic dynamics (issue: world foundation)."""

import pytest

from acquire_pymunk import n_room_scenario
from acquire_pymunk.cli import main
from acquire_pymunk.validate import compare_backends

from .conftest import SCENARIOS


@pytest.mark.slow
@pytest.mark.parametrize("scenario_name", SCENARIOS)
def test_long_random_rollouts_agree(scenario_name):
    report = compare_backends(scenario_name, rollouts=20, steps=5000, seed=2024, sonar_every=5)
    assert report.mismatches == 0
    assert report.collisions > 1000  # the rollouts do exercise the collision rule
    assert report.max_position_deviation == 0.0
    assert report.max_heading_deviation == 0.0
    assert report.max_speed_deviation == 0.0
    assert report.max_sonar_deviation <= 1e-9
    assert report.ok


def test_generated_grid_world_agrees():
    report = compare_backends(n_room_scenario(6, "grid"), rollouts=3, steps=2000, seed=7)
    assert report.ok and report.mismatches == 0


def test_validate_command_prints_the_table(capsys):
    assert main(["validate", "two_rooms", "--rollouts", "2", "--steps", "200"]) == 0
    out = capsys.readouterr().out
    assert "mismatches" in out and "two_rooms" in out and "ok" in out


def test_validate_command_rejects_a_bad_file_before_running(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[[rooms]]\nname = "A"\nmin = [0, 0]\nmax = [0, 1]\n')
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err and "rooms[0].max" in err


def test_validate_command_fails_on_a_mismatch(monkeypatch, capsys):
    import acquire_pymunk.validate as v

    real = v.compare_backends

    def broken(*args, **kwargs):
        r = real(*args, **kwargs)
        return type(r)(**{**r.__dict__, "mismatches": 1})

    monkeypatch.setattr(v, "compare_backends", broken)
    assert main(["validate", "two_rooms", "--rollouts", "1", "--steps", "50"]) == 1
    assert "FAIL" in capsys.readouterr().out
