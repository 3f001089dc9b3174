"""Any number of sonars works for every agent: the tilings and the clustering derive from the
scenario's sensors (SonarRoles), and the paper's five sonars keep their features exactly."""

from __future__ import annotations

import re

import numpy as np
import pytest

from acquire_pymunk import load_scenario
from acquire_pymunk.experiments import AGENT_KINDS, ExperimentConfig, LocalExecutor, run_experiment
from acquire_pymunk.learning.features import SonarRoles, macro_features, paper_features
from acquire_pymunk.scenario import bundled_scenario_dir

WORLDS = {
    "3-sonars": "[0.0, 90.0, -90.0]",
    "6-sonars": "[0.0, 30.0, -30.0, 90.0, -90.0, 180.0]",
    "rear-only": "[180.0, 120.0]",
}


def _world(tmp_path, bearings: str) -> str:
    text = (bundled_scenario_dir() / "two_rooms.toml").read_text()
    text = re.sub(r"^sonar_bearings_deg = \[.*\]", f"sonar_bearings_deg = {bearings}", text,
                  flags=re.M)  # fmt: skip
    path = tmp_path / "world.toml"
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("world", sorted(WORLDS))
def test_every_agent_runs_end_to_end(world, tmp_path):
    cfg = ExperimentConfig(
        scenario=_world(tmp_path, WORLDS[world]), agents=tuple(AGENT_KINDS), runs=1,
        steps=20_000, curve_stride=1000,
    )  # fmt: skip
    results = {r.agent: r for r in run_experiment(cfg, tmp_path / "exp", LocalExecutor(2))}
    assert set(results) == set(AGENT_KINDS)
    assert results["scripted"].total_reward > 0
    assert len(results["doorway"].macro_names) == 2


def test_the_paper_sonars_keep_their_resolutions():
    two = load_scenario("two_rooms")
    roles = SonarRoles.of(two.sensors)
    assert roles.ahead == "sonar_0" and roles.forward == ("sonar_0", "sonar_30", "sonar_-30")
    main = {t.name: t for t in paper_features(two.sensors, 2).tilings}
    assert main["door"].variables[3:6] == roles.forward
    assert main["door"].resolutions == (1, 4, 8, 3, 2, 2, 2, 3, 1)
    assert main["sonars"].resolutions == (3, 2, 2, 1, 1, 1, 2, 3, 1)
    assert main["food_slice_0"].resolutions == (4, 2, 3, 2, 1, 1, 1, 1)
    macro = {t.name: t for t in macro_features(two.sensors, 2).tilings}
    assert macro["sonars"].resolutions == (2, 2, 2, 1, 1, 2, 3)


def test_roles_of_a_world_without_a_forward_sonar():
    from acquire_pymunk.scenario import SensorSpec

    roles = SonarRoles.of(SensorSpec(sonar_bearings_deg=(180.0, 120.0)))
    assert roles.ahead is None and roles.forward == ()
    assert roles.resolutions(ahead=3, forward=2, rear=1) == (1, 1)
    door = paper_features(SensorSpec(sonar_bearings_deg=(180.0, 120.0)), 2).tilings[0]
    assert not any(v.startswith("sonar_") for v in door.variables)
    assert np.all(np.array(door.resolutions) >= 1)
