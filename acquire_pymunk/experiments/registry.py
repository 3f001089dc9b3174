"""The registry of agent kinds: the one place an agent is named, described and built.

The CLI's ``--agent`` choices, the config's validation, the runner, the figures and the report all
read :data:`AGENT_KINDS`. A new kind is one :func:`register_agent` call, with a module-level
builder (each run carries its spec to the worker, pickled, so a lambda would not travel)::

    def eager(env, config):
        learning = replace(config.learning, epsilon=0.3)
        return PrimitiveQAgent(env.scenario, env.observation_names, 13, learning)

    register_agent(AgentSpec("eager", "primitive Q-learning with ε = 0.3", eager))

>>> sorted(AGENT_KINDS)
['acquire', 'acquire-controller', 'acquire-early-near', 'acquire-interrupt', 'acquire-interrupt-unreachable', 'acquire-joint', 'acquire-paper', 'acquire-unreachable', 'doorway', 'doorway-controller', 'doorway-interrupt', 'doorway-joint', 'doorway-joint-replay', 'doorway-paper', 'primitive', 'scripted']
>>> agent_spec("doorway").description
'hand-coded doorway macros'
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import TYPE_CHECKING, Any

from acquire_pymunk.errors import ConfigError

if TYPE_CHECKING:  # the builders import the agents lazily: the registry is read by config.py
    from acquire_pymunk.env import ForagingEnv
    from acquire_pymunk.experiments.config import ExperimentConfig

__all__ = [
    "AGENT_KINDS",
    "DOOR_CONTROLLER",
    "EARLY_NEAR_DISCOVERY",
    "INTERRUPT_DISCOVERY",
    "INTERRUPT_LEARNING",
    "JOINT_MACROS",
    "PAPER_DISCOVERY",
    "PAPER_LEARNING",
    "AgentRole",
    "AgentSpec",
    "Variant",
    "agent_spec",
    "register_agent",
]


class AgentRole(StrEnum):
    """How the figures and the report treat an agent's runs."""

    DISCOVERS = "discovers"
    """Grows its own macros: its runs are split by where their subgoals lie (Figure 2)."""
    LEARNER = "learner"
    """A learning baseline: a line with its confidence band."""
    REFERENCE = "reference"
    """A fixed controller: a reference line that does not set the scale."""


@dataclass(frozen=True)
class AgentSpec:
    """One kind of agent an experiment can run."""

    name: str
    """The name used by ``--agent``, run files and tables."""
    description: str
    """What the agent is, for legends and reports."""
    build: Callable[[ForagingEnv, ExperimentConfig], Any]
    """Makes a fresh agent for an environment and an experiment's config."""
    role: AgentRole = AgentRole.LEARNER
    records_subgoals: bool = False
    """Whether its macros' subgoals are mapped to the world (``SubgoalMap``) during a run."""
    colour: str = "#6a4c93"
    """Its colour in the figures."""

    def __post_init__(self) -> None:
        if not self.name or not self.name.replace("_", "").replace("-", "").isalnum():
            raise ConfigError("name", self.name, "must be letters, digits, '-' or '_'")
        object.__setattr__(self, "role", AgentRole(self.role))


AGENT_KINDS: dict[str, AgentSpec] = {}
"""Every registered agent kind, by name, in registration order."""


def register_agent(spec: AgentSpec, *, replace: bool = False) -> AgentSpec:
    """Add ``spec`` to :data:`AGENT_KINDS` (an existing name needs ``replace=True``)."""
    if spec.name in AGENT_KINDS and not replace:
        raise ConfigError("agent", spec.name, "is registered already (pass replace=True)")
    AGENT_KINDS[spec.name] = spec
    return spec


def agent_spec(name: str) -> AgentSpec:
    """The registered kind called ``name``.

    Raises:
        ConfigError: for a name no kind is registered under.
    """
    try:
        return AGENT_KINDS[name]
    except (KeyError, TypeError):
        raise ConfigError("agents", name, f"unknown agent; known: {sorted(AGENT_KINDS)}") from None


@dataclass(frozen=True)
class Variant:
    """A builder: the registered kind ``base`` with some learning and discovery parameters
    replaced (picklable, so a variant registered in a script runs on any worker).

    >>> spec = AgentSpec("eager", "primitive, ε = 0.3", Variant("primitive", {"epsilon": 0.3}))
    """

    base: str
    learning: Mapping[str, Any] = field(default_factory=dict)
    discovery: Mapping[str, Any] = field(default_factory=dict)

    def __call__(self, env: ForagingEnv, config: ExperimentConfig) -> Any:
        """Build ``base`` for ``env`` under ``config`` with the replacements."""
        try:
            varied = replace(
                config,
                learning=replace(config.learning, **self.learning),
                discovery=replace(config.discovery, **self.discovery),
            )
        except TypeError as err:  # an unknown parameter name
            raise ConfigError("variant", self.base, str(err)) from None
        return agent_spec(self.base).build(env, varied)


PAPER_LEARNING: dict[str, Any] = {
    "macro_values": "smdp",
    "interruption": False,
    "interruption_margin": 0.0,
    "exploration": "all",
    "new_macro_value": "initial",
    "macro_timeout": 100,
    "intra_option_weight": "greedy",
    "macro_gamma": 0.99,
    "doorway_initiation": "room",
    "macro_features": "split",
    "macro_replay": 0,
}
"""The paper's configuration of the macro levers (issue 12) that the defaults change:
``LearningConfig(**PAPER_LEARNING)`` is the configuration ``--preset paper`` runs."""
PAPER_DISCOVERY: dict[str, Any] = {
    "subgoal": "cluster",
    "subgoal_initiation": "anywhere",
    "filter": "paper",
    "k": 10,
    "candidate_order": "support",
    "subgoal_radius_scale": 1.0,
}
"""The paper's subgoal kind, initiation, filter, trajectories looked at, candidate order and band
radius (``DiscoveryConfig(**PAPER_DISCOVERY)``)."""
INTERRUPT_LEARNING: dict[str, Any] = {
    "interruption": True,
    "interruption_margin": 0.05,
    "macro_features": "split",
    "macro_replay": 0,
}
"""The learning defaults of rounds 2–9 that round 10 changed: interruption with a margin of 0.05,
the macros' two summed tilings, no replay (``acquire-interrupt``, ``doorway-interrupt``)."""
INTERRUPT_DISCOVERY: dict[str, Any] = {"k": 10, "candidate_order": "support",
                                       "subgoal_radius_scale": 1.0}  # fmt: skip
"""The discovery defaults of rounds 6–9 that round 10 changed (SPEC §7's k = 10, the paper's
candidate order, bands as deep as the cluster radius)."""


def _primitives(env: ForagingEnv) -> tuple[Any, tuple[str, ...], int]:
    return env.scenario, env.observation_names, int(env.action_space.n)


def _acquire(env: ForagingEnv, config: ExperimentConfig) -> Any:
    from acquire_pymunk.discovery.acquire import AcquireMacrosAgent

    return AcquireMacrosAgent(*_primitives(env), config.learning, config.discovery)


def _primitive(env: ForagingEnv, config: ExperimentConfig) -> Any:
    from acquire_pymunk.learning.agents import PrimitiveQAgent

    return PrimitiveQAgent(*_primitives(env), config.learning)


def _doorway(env: ForagingEnv, config: ExperimentConfig) -> Any:
    from acquire_pymunk.learning.agents import DoorwayMacroAgent

    return DoorwayMacroAgent(*_primitives(env), config.learning)


def _scripted(env: ForagingEnv, config: ExperimentConfig) -> Any:
    from acquire_pymunk.learning.agents import ScriptedForager
    from acquire_pymunk.learning.tiles import SonarRoles

    return ScriptedForager(
        env.observation_names, ahead_sonar=SonarRoles.of(env.scenario.sensors).ahead
    )


register_agent(
    AgentSpec("acquire", "acQuire-macros", _acquire, AgentRole.DISCOVERS, True, "#d62828")
)  # the defaults: since round 10 those of `acquire-early-near` below
register_agent(AgentSpec("primitive", "primitive actions only", _primitive, colour="#264653"))
register_agent(
    AgentSpec("doorway", "hand-coded doorway macros", _doorway, records_subgoals=True,
              colour="#2a9d8f")
)  # fmt: skip
register_agent(
    AgentSpec("acquire-paper", "acQuire-macros, the paper's configuration",
              Variant("acquire", PAPER_LEARNING, PAPER_DISCOVERY), AgentRole.DISCOVERS, True,
              "#f4a261")
)  # fmt: skip
register_agent(
    AgentSpec("acquire-unreachable", "CONTROL: acQuire-macros whose subgoals are never reached",
              Variant("acquire", {}, {"subgoal": "unreachable"}), records_subgoals=True,
              colour="#9d4edd")
)  # fmt: skip
register_agent(
    AgentSpec("doorway-paper", "hand-coded doorway macros, the paper's configuration",
              Variant("doorway", PAPER_LEARNING), records_subgoals=True, colour="#8ab17d")
)  # fmt: skip
# The kinds below keep what they were measured as in the README's rounds: each is written over
# the defaults of rounds 6-9 (INTERRUPT_*), so a later change of the defaults leaves it alone.
register_agent(
    AgentSpec("acquire-interrupt",
              "acQuire-macros, the defaults of rounds 6-9: interruption, the macros' split "
              "tilings, no replay, discovery from 10 trajectories",
              Variant("acquire", INTERRUPT_LEARNING, INTERRUPT_DISCOVERY), AgentRole.DISCOVERS,
              True, "#e63946")
)  # fmt: skip
register_agent(
    AgentSpec("acquire-interrupt-unreachable",
              "CONTROL: acquire-interrupt whose subgoals are never reached",
              Variant("acquire", INTERRUPT_LEARNING,
                      {**INTERRUPT_DISCOVERY, "subgoal": "unreachable"}),
              records_subgoals=True, colour="#c77dff")
)  # fmt: skip
register_agent(
    AgentSpec("doorway-interrupt",
              "hand-coded doorway macros, the defaults of rounds 2-9: interruption, split tilings",
              Variant("doorway", INTERRUPT_LEARNING), records_subgoals=True, colour="#52b788")
)  # fmt: skip
DOOR_CONTROLLER: dict[str, Any] = {
    **INTERRUPT_LEARNING,
    "macro_policy": "door_controller",
    "interruption": False,
}
"""Macros that follow the fixed door controller, run to their end (issue 12, round 7)."""
register_agent(
    AgentSpec("doorway-controller",
              "hand-coded doorway macros with the door controller as their policy, no interruption",
              Variant("doorway", DOOR_CONTROLLER), records_subgoals=True, colour="#1d3557")
)  # fmt: skip
register_agent(
    AgentSpec("acquire-controller",
              "DIAGNOSTIC: acQuire's discovered subgoals, the door controller as every macro's "
              "policy, no interruption",
              Variant("acquire", DOOR_CONTROLLER, INTERRUPT_DISCOVERY), AgentRole.DISCOVERS, True,
              "#e76f51")
)  # fmt: skip
JOINT_MACROS: dict[str, Any] = {
    **INTERRUPT_LEARNING,
    "macro_features": "joint",
    "interruption": False,
}
"""Learnt macro policies on one joint tiling, run to their end, no replay (issue 12, round 8)."""
register_agent(
    AgentSpec("doorway-joint",
              "hand-coded doorway macros, their learnt values on one joint tiling, no interruption",
              Variant("doorway", JOINT_MACROS), records_subgoals=True, colour="#457b9d")
)  # fmt: skip
register_agent(
    AgentSpec("doorway-joint-replay",
              "doorway-joint, with replay of 4 stored transitions per step for the macros' values "
              "(the doorway defaults since round 10)",
              Variant("doorway", {**JOINT_MACROS, "macro_replay": 4}), records_subgoals=True,
              colour="#023e8a")
)  # fmt: skip
register_agent(
    AgentSpec("acquire-joint",
              "acQuire-macros, the macros' learnt values on one joint tiling, no interruption",
              Variant("acquire", JOINT_MACROS, INTERRUPT_DISCOVERY), AgentRole.DISCOVERS, True,
              "#bc4749")
)  # fmt: skip
EARLY_NEAR_DISCOVERY: dict[str, Any] = {
    "k": 5,
    "candidate_order": "nearest",
    "subgoal_radius_scale": 0.25,
}
"""Discovery from the last 5 trajectories, of the candidate nearest the door, with a band a
quarter as deep (issue 12, round 9; the discovery defaults since round 10)."""
register_agent(
    AgentSpec("acquire-early-near",
              "acquire-joint with replay of 4 transitions per step, discovery from the last 5 "
              "trajectories of the candidate nearest the door, bands a quarter as deep (the "
              "acquire defaults since round 10)",
              Variant("acquire", {**JOINT_MACROS, "macro_replay": 4},
                      {**INTERRUPT_DISCOVERY, **EARLY_NEAR_DISCOVERY}),
              AgentRole.DISCOVERS, True, "#9a031e")
)  # fmt: skip
register_agent(
    AgentSpec("scripted", "scripted forager (no learning)", _scripted, AgentRole.REFERENCE,
              colour="#6c757d")
)  # fmt: skip
