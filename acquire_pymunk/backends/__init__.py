"""Simulator backends: ``analytic`` (exact geometry in NumPy) and ``pymunk`` (a Pymunk space)."""

from __future__ import annotations

from enum import StrEnum

from acquire_pymunk.backends.analytic import AnalyticSimulator
from acquire_pymunk.backends.base import Simulator, check_state, start_state
from acquire_pymunk.backends.pymunk_backend import PymunkSimulator
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.scenario import Scenario, load_scenario

__all__ = [
    "AnalyticSimulator",
    "Backend",
    "PymunkSimulator",
    "Simulator",
    "check_state",
    "make_simulator",
    "start_state",
]


class Backend(StrEnum):
    """The physics backends."""

    ANALYTIC = "analytic"
    PYMUNK = "pymunk"


def make_simulator(scenario: Scenario | str, backend: Backend | str = Backend.PYMUNK) -> Simulator:
    """Build a simulator of ``scenario`` on ``backend``.

    >>> make_simulator("two_rooms", "analytic").state
    RobotState(x=5.0, y=1.0, theta=1.5707963267948966, v=0.0, omega=0.0)
    """
    try:
        kind = Backend(backend)
    except ValueError:
        allowed = ", ".join(repr(b.value) for b in Backend)
        raise ConfigError("backend", backend, f"must be one of {allowed}") from None
    scenario = load_scenario(scenario)
    if kind is Backend.ANALYTIC:
        return AnalyticSimulator(scenario)
    return PymunkSimulator(scenario)
