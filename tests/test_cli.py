"""The acquire-pymunk scenario subcommands."""

import subprocess
import sys

from acquire_pymunk import load_scenario
from acquire_pymunk.cli import main
from acquire_pymunk.scenario import bundled_scenario_dir


def test_scenario_list(capsys):
    assert main(["scenario", "list", "--names"]) == 0
    assert capsys.readouterr().out.split() == [
        "four_rooms",
        "four_rooms_moving",
        "gaps",
        "nine_rooms_moving",
        "three_rooms",
        "three_rooms_moving",
        "two_rooms",
    ]


def test_scenario_show_prints_a_summary_and_saves_a_map(tmp_path, capsys):
    picture = tmp_path / "maps" / "two.png"
    assert main(["scenario", "show", "two_rooms", "--picture", str(picture)]) == 0
    out = capsys.readouterr().out
    assert "2 rooms, 1 doors" in out and "door 0 A-B centre (10, 5) width 3" in out
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_scenario_show_fails_on_a_bad_file(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    good = bundled_scenario_dir() / "two_rooms.toml"
    bad.write_text(good.read_text().replace("max_speed = 0.5", "max_speed = 2.0"))
    assert main(["scenario", "show", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err and "dynamics.max_speed = 2.0" in err and "diameter" in err


def test_scenario_new_writes_a_valid_file(tmp_path, capsys):
    out = tmp_path / "grid6.toml"
    assert main(["scenario", "new", "--rooms", "6", "--layout", "grid", "-o", str(out)]) == 0
    s = load_scenario(out)
    assert s.name == "grid6" and s.n_rooms == 6 and s.n_doors == 7
    assert not s.sensors.door_sides and not s.sensors.compass
    more = tmp_path / "grid6c.toml"
    assert (
        main(["scenario", "new", "--rooms", "6", "--door-sides", "--compass", "-o", str(more)]) == 0
    )
    assert load_scenario(more).sensors.door_sides and load_scenario(more).sensors.compass


def test_console_script_runs_as_a_module():
    done = subprocess.run(
        [sys.executable, "-m", "acquire_pymunk.cli", "scenario", "list"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "two_rooms" in done.stdout
