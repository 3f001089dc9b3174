"""A built wheel carries the bundled scenarios, so a non-editable install can load them."""

import os
import subprocess
import sys
import tomllib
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


def _run_unpacked(
    wheel: Path, tmp_path: Path, code: str, *args: str
) -> subprocess.CompletedProcess:
    """Run ``code`` (or, with ``args``, ``python -m``) with only the unpacked wheel on the path,
    outside the checkout."""
    site = tmp_path / "site"
    if not site.exists():
        zipfile.ZipFile(wheel).extractall(site)
    env = {**os.environ, "PYTHONPATH": str(site)}
    argv = [sys.executable, "-m", code, *args] if args else [sys.executable, "-c", code]
    done = subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return done


def test_the_installed_package_runs_an_experiment_plots_validates_and_writes_a_world(
    wheel, tmp_path
):
    """What a user does first, with the wheel's code only and no git checkout around it."""
    cli = "acquire_pymunk.cli"
    _run_unpacked(wheel, tmp_path, cli, "run", "--preset", "quick", "--runs", "1", "--steps",
                  "4000", "--curve-stride", "500", "--workers", "2", "--out", "q")  # fmt: skip
    report = (tmp_path / "q" / "report.md").read_text()
    assert "not from a git checkout" in report and "| acquire | 1 |" in report
    (tmp_path / "q" / "report.md").unlink()
    _run_unpacked(wheel, tmp_path, cli, "plot", "q")
    assert (tmp_path / "q" / "report.md").is_file()
    _run_unpacked(
        wheel, tmp_path, cli, "validate", "two_rooms", "--rollouts", "1", "--steps", "300"
    )
    _run_unpacked(wheel, tmp_path, cli, "scenario", "new", "--rooms", "3", "-o", "three.toml")
    assert "[[rooms]]" in (tmp_path / "three.toml").read_text()


def test_unpacked_wheel_loads_bundled_scenarios_outside_the_checkout(wheel, tmp_path):
    site = tmp_path / "site"
    done = _run_unpacked(
        wheel,
        tmp_path,
        "import acquire_pymunk, pathlib; "
        "s = acquire_pymunk.load_scenario('four_rooms'); "
        f"assert pathlib.Path(acquire_pymunk.__file__).is_relative_to(pathlib.Path(r'{site}')); "
        "print(s.n_rooms, s.source)",
    )
    assert done.stdout.startswith("4 ") and str(site) in done.stdout


def test_wheel_metadata_licence_and_attribution(wheel):
    z = zipfile.ZipFile(wheel)
    meta_name = next(n for n in z.namelist() if n.endswith(".dist-info/METADATA"))
    meta = z.read(meta_name).decode()
    assert "License-Expression: MIT" in meta
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in z.namelist())
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    assert "Classifier: Intended Audience :: Science/Research" in meta
    assert "Project-URL: " in meta
    summary = next(line for line in meta.splitlines() if line.startswith("Summary: "))
    title = "acQuire-macros: An Algorithm for Automatically Learning Macro-actions"
    readme_intro = (ROOT / "README.md").read_text().split("\n\n")[1]
    for text in (" ".join(summary.split()), " ".join(readme_intro.split())):
        assert "McGovern" in text and title in text and "Sutton" not in text


def test_unpacked_wheel_has_a_version_and_no_git_commit(wheel, tmp_path):
    done = _run_unpacked(
        wheel,
        tmp_path,
        "import acquire_pymunk; from acquire_pymunk.experiments.provenance import git_commit; "
        "print(acquire_pymunk.__version__, git_commit())",
    )
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert done.stdout.split()[0] == version and "(None, None)" in done.stdout
