"""Agent classes and agent kinds: the one place an agent is named, configured and built.

An :class:`AgentClass` says how to build an agent (primitive Q-learning, the hand-coded doorway
macros, acQuire-macros, the scripted forager). An :class:`AgentKind` is a class with its *whole*
configuration: it means the same in every experiment and under every preset. ``--agent`` takes a
registered kind's name or an agent file (``agent_file``); ``acquire-pymunk agents show KIND``
prints a kind as such a file, so a variant is a file, not code.

>>> sorted(AGENT_KINDS)[:6]
['acquire', 'acquire-paper', 'acquire-random', 'acquire-unreachable', 'betweenness', 'betweenness-random']
>>> sorted(AGENT_KINDS)[6:11]
['doorway', 'doorway-paper', 'eigenoptions', 'eigenoptions-random', 'louvain']
>>> sorted(AGENT_KINDS)[11:]
['louvain-random', 'primitive', 'primitive-lambda', 'scripted']
>>> agent_kind("doorway").learning.macro_replay
4

A new class or kind is one call (in a package, from an entry point: ``plugins``)::

    def eager(env, kind):
        return PrimitiveQAgent(env.scenario, env.observation_names, 13, kind.learning)

    register_agent_class(AgentClass("eager", eager))
    register_agent(AgentKind("eager", "eager", "primitive Q-learning, ε = 0.3",
                             LearningConfig(epsilon=0.3)))
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING, Any

from acquire_pymunk._checks import check_text
from acquire_pymunk.discovery.config import PAPER_DISCOVERY, DiscoveryConfig
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.config import PAPER_LEARNING, LearningConfig
from acquire_pymunk.plugins import load_plugins, plugin_errors

if TYPE_CHECKING:  # the builders import the agents lazily: the registry is read by config.py
    from acquire_pymunk.env import ForagingEnv

__all__ = [
    "AGENT_CLASSES",
    "AGENT_KINDS",
    "AgentClass",
    "AgentKind",
    "AgentRole",
    "agent_class",
    "agent_kind",
    "register_agent",
    "register_agent_class",
]


class AgentRole(StrEnum):
    """How the figures and the report treat an agent's runs."""

    DISCOVERS = "discovers"
    """Grows its own macros: its runs are split by where their subgoals lie (Figure 2)."""
    LEARNER = "learner"
    """A learning baseline: a line with its confidence band."""
    REFERENCE = "reference"
    """A fixed controller: a reference line that does not set the scale."""


MAX_NAME = 100
"""The longest agent name: its run files are ``<name>-<k>.npz`` (a file name has 255 bytes)."""


def _check_name(field: str, name: object) -> str:
    if (
        not isinstance(name, str)
        or not name
        or not name.replace("_", "").replace("-", "").isalnum()
    ):
        raise ConfigError(field, name, "must be letters, digits, '-' or '_'")
    if len(name) > MAX_NAME:
        raise ConfigError(field, name, f"must be at most {MAX_NAME} characters")
    return name


def _check_colour(colour: object) -> None:
    """A colour matplotlib draws (``#rrggbb``, a name, …): checked before any run."""
    from matplotlib.colors import is_color_like

    check_text("colour", colour, empty=False)
    if not is_color_like(colour):
        raise ConfigError("colour", colour, "is not a colour (e.g. '#d62828' or 'teal')")


@dataclass(frozen=True)
class AgentClass:
    """How to build agents of one class from a kind's configuration."""

    name: str
    """The name agent files and kinds give as ``agent``."""
    build: Callable[[ForagingEnv, AgentKind], Any]
    """Makes a fresh agent for an environment (a module-level function: runs carry it to their
    workers, pickled)."""
    learns: bool = True
    """Its kinds carry a ``LearningConfig``."""
    discovers: bool = False
    """Its kinds carry a ``DiscoveryConfig``."""
    role: AgentRole = AgentRole.LEARNER
    """The role of its kinds unless a kind says otherwise."""
    records_subgoals: bool = False
    """Whether its macros' subgoals are mapped to the world (``SubgoalMap``) during a run."""
    takes_macros: bool = False
    """Whether its agents can start from a trained agent's macros (``run --init-from``)."""

    def __post_init__(self) -> None:
        _check_name("agent", self.name)
        object.__setattr__(self, "role", AgentRole(self.role))


@dataclass(frozen=True)
class AgentKind:
    """A complete agent: its class and every parameter; what ``--agent`` names."""

    name: str
    """The name used by ``--agent``, run files and tables."""
    agent: str
    """Its class, in :data:`AGENT_CLASSES`."""
    description: str = ""
    """What the agent is, for legends and reports."""
    learning: LearningConfig | None = None
    """Its learning parameters (default: the defaults; none for a class that does not learn)."""
    discovery: DiscoveryConfig | None = None
    """Its discovery parameters (default: the defaults; only for a class that discovers)."""
    role: AgentRole | None = None
    """How the figures treat it (default: its class's role)."""
    colour: str = "#6a4c93"
    """Its colour in the figures."""

    def __post_init__(self) -> None:
        _check_name("name", self.name)
        cls = agent_class(self.agent)
        for part, wanted, kind in (
            ("learning", cls.learns, LearningConfig),
            ("discovery", cls.discovers, DiscoveryConfig),
        ):
            value = getattr(self, part)
            if wanted and value is None:
                object.__setattr__(self, part, kind())
            elif wanted and not isinstance(value, kind):
                raise ConfigError(part, value, f"must be a {kind.__name__}")
            elif not wanted and value is not None:
                raise ConfigError(part, "...", f"an agent of class {self.agent!r} has none")
        object.__setattr__(self, "role", AgentRole(self.role or cls.role))
        check_text("description", self.description)
        _check_colour(self.colour)

    @property
    def records_subgoals(self) -> bool:
        """Whether its macros' subgoals are mapped to the world during a run (its class's)."""
        return agent_class(self.agent).records_subgoals

    def build(self, env: ForagingEnv) -> Any:
        """A fresh agent of this kind for ``env``."""
        return agent_class(self.agent).build(env, self)


AGENT_CLASSES: dict[str, AgentClass] = {}
"""Every registered agent class, by name."""
AGENT_KINDS: dict[str, AgentKind] = {}
"""Every registered agent kind, by name, in registration order."""


def register_agent_class(cls: AgentClass, *, replace: bool = False) -> AgentClass:
    """Add ``cls`` to :data:`AGENT_CLASSES` (an existing name needs ``replace=True``)."""
    if cls.name in AGENT_CLASSES and not replace:
        raise ConfigError("agent", cls.name, "is registered already (pass replace=True)")
    AGENT_CLASSES[cls.name] = cls
    return cls


def register_agent(kind: AgentKind, *, replace: bool = False) -> AgentKind:
    """Add ``kind`` to :data:`AGENT_KINDS` (an existing name needs ``replace=True``)."""
    if kind.name in AGENT_KINDS and not replace:
        raise ConfigError("agent", kind.name, "is registered already (pass replace=True)")
    AGENT_KINDS[kind.name] = kind
    return kind


def _lookup(table: dict, what: str, name: str):
    if name not in table:
        load_plugins()
    try:
        return table[name]
    except (KeyError, TypeError):
        failed = plugin_errors()
        hint = f"; plugins that failed to load: {failed}" if failed else ""
        raise ConfigError(what, name, f"unknown; known: {sorted(table)}{hint}") from None


def agent_class(name: str) -> AgentClass:
    """The registered class called ``name`` (plugins included).

    Raises:
        ConfigError: for a name no class is registered under.
    """
    return _lookup(AGENT_CLASSES, "agent", name)


def agent_kind(name: str) -> AgentKind:
    """The registered kind called ``name`` (plugins included).

    Raises:
        ConfigError: for a name no kind is registered under.
    """
    return _lookup(AGENT_KINDS, "agents", name)


# ---- the built-in classes ----------------------------------------------------------------------
def _primitives(env: ForagingEnv) -> tuple[Any, tuple[str, ...], int]:
    return env.scenario, env.observation_names, int(env.action_space.n)


def build_acquire(env: ForagingEnv, kind: AgentKind) -> Any:
    """An ``AcquireMacrosAgent`` with the kind's learning and discovery parameters."""
    from acquire_pymunk.discovery.acquire import AcquireMacrosAgent

    return AcquireMacrosAgent(*_primitives(env), kind.learning, kind.discovery)


def build_primitive(env: ForagingEnv, kind: AgentKind) -> Any:
    """A ``PrimitiveQAgent`` with the kind's learning parameters."""
    from acquire_pymunk.learning.baselines import PrimitiveQAgent

    return PrimitiveQAgent(*_primitives(env), kind.learning)


def build_doorway(env: ForagingEnv, kind: AgentKind) -> Any:
    """A ``DoorwayMacroAgent`` with the kind's learning parameters."""
    from acquire_pymunk.learning.baselines import DoorwayMacroAgent

    return DoorwayMacroAgent(*_primitives(env), kind.learning)


def build_scripted(env: ForagingEnv, kind: AgentKind) -> Any:
    """The ``ScriptedForager`` (it steers by the sonar ahead, if the robot has one, and tours
    the rooms if it senses their sides)."""
    from acquire_pymunk.learning.agents import admissible_bounds
    from acquire_pymunk.learning.features import SonarRoles
    from acquire_pymunk.learning.scripted import ScriptedForager, room_tour

    s = env.scenario
    ahead = SonarRoles.of(s.sensors).ahead
    bounds = admissible_bounds(s, env.observation_names)
    tour = room_tour(s) if s.sensors.door_sides else None
    return ScriptedForager(env.observation_names, ahead_sonar=ahead, bounds=bounds, tour=tour)


register_agent_class(AgentClass("acquire", build_acquire, discovers=True,
                                role=AgentRole.DISCOVERS, records_subgoals=True,
                                takes_macros=True))  # fmt: skip
register_agent_class(AgentClass("doorway", build_doorway, records_subgoals=True,
                                takes_macros=True))  # fmt: skip
register_agent_class(AgentClass("primitive", build_primitive))
register_agent_class(AgentClass("scripted", build_scripted, learns=False,
                                role=AgentRole.REFERENCE))  # fmt: skip

# ---- the built-in kinds: the defaults, the paper's configuration, the baselines, the control ---
_PAPER = LearningConfig(**PAPER_LEARNING)
register_agent(AgentKind("acquire", "acquire", "acQuire-macros (the default configuration)",
                         colour="#d62828"))  # fmt: skip
register_agent(AgentKind("acquire-paper", "acquire", "acQuire-macros, the paper's configuration",
                         _PAPER, DiscoveryConfig(**PAPER_DISCOVERY), colour="#f4a261"))  # fmt: skip
register_agent(AgentKind(
    "acquire-unreachable", "acquire",
    "CONTROL: acQuire-macros whose subgoals are never reached (the default otherwise)",
    discovery=DiscoveryConfig(subgoal="unreachable"), role=AgentRole.LEARNER, colour="#9d4edd",
))  # fmt: skip
register_agent(AgentKind(
    "acquire-random", "acquire",
    "CONTROL: acQuire-macros whose subgoals are random visited clusters (the default otherwise)",
    discovery=DiscoveryConfig(subgoal_source="random"), role=AgentRole.LEARNER, colour="#e9c46a",
))  # fmt: skip
_PEERS = {  # the field's graph methods on the same macro learner (discovery.graph)
    "eigenoptions": ("eigen", "eigenoptions' subgoals (Machado et al. 2017) on the graph of "
                     "visited clusters", "#3a86ff"),
    "betweenness": ("betweenness", "subgoals at local maxima of betweenness (Şimşek & Barto "
                    "2008) on the graph of visited clusters", "#8338ec"),
    "louvain": ("louvain", "subgoals where Louvain's communities meet (Louvain skills, Evans & "
                "Şimşek 2023) on the graph of visited clusters", "#fb5607"),
}  # fmt: skip
for _name, (_source, _what, _colour) in _PEERS.items():
    _peer = DiscoveryConfig(subgoal_source=_source, candidate_order="support")
    register_agent(AgentKind(_name, "acquire", f"{_what}, the default acQuire otherwise",
                             discovery=_peer, colour=_colour))  # fmt: skip
    register_agent(AgentKind(
        f"{_name}-random", "acquire",
        f"CONTROL: {_name} whose subgoals are random visited clusters (as many, as often)",
        discovery=DiscoveryConfig(subgoal_source=f"{_source}-random", candidate_order="support"),
        role=AgentRole.LEARNER, colour="#adb5bd",
    ))  # fmt: skip
register_agent(AgentKind("doorway", "doorway", "hand-coded doorway macros", colour="#2a9d8f"))
register_agent(AgentKind("doorway-paper", "doorway",
                         "hand-coded doorway macros, the paper's configuration", _PAPER,
                         colour="#8ab17d"))  # fmt: skip
register_agent(AgentKind("primitive", "primitive", "primitive actions only", colour="#264653"))
register_agent(AgentKind(
    "primitive-lambda", "primitive",
    "primitive actions only, Watkins's Q(λ) with replacing traces (Sutton 1996), λ = 0.9",
    LearningConfig(trace_decay=0.9), colour="#577590",
))  # fmt: skip
register_agent(AgentKind("scripted", "scripted", "scripted forager (no learning)",
                         colour="#6c757d"))  # fmt: skip
