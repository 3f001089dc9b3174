"""A built wheel carries the bundled scenarios, so a non-editable install can load them."""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    done = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(ROOT)],
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        pytest.fail(f"building the wheel failed:\n{done.stderr[-2000:]}")
    return next(out.glob("acquire_pymunk-*.whl"))


def test_wheel_contains_scenarios_and_marker(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for s in ("two_rooms", "three_rooms", "four_rooms"):
        assert f"acquire_pymunk/scenarios/{s}.toml" in names
    assert "acquire_pymunk/py.typed" in names


def test_unpacked_wheel_loads_bundled_scenarios_outside_the_checkout(wheel, tmp_path):
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = (
        "import acquire_pymunk, pathlib; "
        "s = acquire_pymunk.load_scenario('four_rooms'); "
        f"assert pathlib.Path(acquire_pymunk.__file__).is_relative_to(pathlib.Path(r'{site}')); "
        "print(s.n_rooms, s.source)"
    )
    env = {**os.environ, "PYTHONPATH": str(site)}
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("4 ") and str(site) in done.stdout
