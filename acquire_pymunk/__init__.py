"""acquire_pymunk: acQuire-macros on a Pymunk-backed robot foraging world.

- the world: a scenario (:func:`load_scenario`, :func:`n_room_scenario`) simulated by one of two
  backends (:func:`make_simulator`), ``pymunk`` or the ``analytic`` reference;
- the task: :class:`ForagingEnv`, registered as ``acquire_pymunk/Foraging-v0``;
- learning: :class:`PrimitiveQAgent`, :class:`DoorwayMacroAgent`, :class:`AcquireMacrosAgent`,
  :class:`ScriptedForager`, driven by :func:`run_agent`;
- experiments: :mod:`acquire_pymunk.experiments` and the ``acquire-pymunk`` command.
"""

from acquire_pymunk._version import package_version
from acquire_pymunk.backends import Backend, Simulator, make_simulator
from acquire_pymunk.discovery import AcquireMacrosAgent, DiscoveryConfig, SubgoalMap
from acquire_pymunk.dynamics import DynamicsParams, RobotState
from acquire_pymunk.env import ENV_ID, ForagingEnv, register_envs
from acquire_pymunk.errors import ConfigError, ScenarioError
from acquire_pymunk.learning import (
    BandSubgoal,
    DoorwayMacroAgent,
    LearningConfig,
    MacroQAgent,
    PrimitiveQAgent,
    RunRecord,
    ScriptedForager,
    run_agent,
)
from acquire_pymunk.saving import load_agent, load_env, save_agent, save_env
from acquire_pymunk.scenario import (
    Scenario,
    bundled_scenarios,
    load_scenario,
    n_room_scenario,
)

__all__ = [
    "ENV_ID",
    "AcquireMacrosAgent",
    "Backend",
    "BandSubgoal",
    "ConfigError",
    "DiscoveryConfig",
    "DoorwayMacroAgent",
    "DynamicsParams",
    "ForagingEnv",
    "LearningConfig",
    "MacroQAgent",
    "PrimitiveQAgent",
    "RobotState",
    "RunRecord",
    "Scenario",
    "ScenarioError",
    "ScriptedForager",
    "Simulator",
    "SubgoalMap",
    "bundled_scenarios",
    "load_agent",
    "load_env",
    "load_scenario",
    "make_simulator",
    "n_room_scenario",
    "run_agent",
    "save_agent",
    "save_env",
]

__version__ = package_version()
"""The installed version (from the package metadata, the one place it is written)."""

register_envs()
