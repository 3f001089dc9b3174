"""Shared fixtures: the bundled scenarios and both backends, with readable test ids."""

from __future__ import annotations

import pytest

from acquire_pymunk import bundled_scenarios, load_scenario
from acquire_pymunk.backends import Backend

TWINS = {"four_rooms_moving": "four_rooms", "three_rooms_moving": "three_rooms"}
"""Bundled worlds that are another bundled world with food that moves: the same geometry, so the
tests of every world's walls, sensors and backends run on the twin only (``test_food`` runs the
schedule on every backend and the Python step)."""
SCENARIOS = [name for name in bundled_scenarios() if name not in TWINS]
BACKENDS = [b.value for b in Backend]


@pytest.fixture(params=SCENARIOS)
def scenario_name(request: pytest.FixtureRequest) -> str:
    return request.param


@pytest.fixture(params=BACKENDS)
def backend(request: pytest.FixtureRequest) -> str:
    return request.param


@pytest.fixture
def two_rooms():
    return load_scenario("two_rooms")
