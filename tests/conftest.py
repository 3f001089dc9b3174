"""Shared fixtures: the bundled scenarios and both backends, with readable test ids."""

from __future__ import annotations

import pytest

from acquire_pymunk import bundled_scenarios, load_scenario
from acquire_pymunk.backends import Backend

SCENARIOS = bundled_scenarios()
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
