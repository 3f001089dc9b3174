"""Experiment configuration: what to run, presets, ``--set KEY=VALUE`` overrides, TOML round trip.

An experiment holds every agent's whole configuration (an :class:`~.registry.AgentKind` each):
a preset only chooses which kinds run, and how long, so a kind means the same under every preset.

>>> cfg = preset("quick")
>>> cfg.runs, cfg.steps, cfg.names
(6, 100000, ('acquire', 'primitive', 'doorway', 'scripted'))
>>> with_overrides(cfg, ["alpha=0.1", "max_macros=5"]).agent("acquire").discovery.max_macros
5
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from enum import StrEnum
from pathlib import Path
from typing import Any

from acquire_pymunk._checks import check_integer, check_text
from acquire_pymunk._toml import parse_toml, toml_document
from acquire_pymunk.backends import Backend
from acquire_pymunk.discovery.config import DiscoveryConfig
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments.agent_file import kind_from_mapping, kind_to_mapping, resolve_agent
from acquire_pymunk.experiments.registry import AgentKind
from acquire_pymunk.learning.config import LearningConfig
from acquire_pymunk.scenario import load_scenario

__all__ = [
    "FORMAT",
    "MAX_RUNS",
    "MAX_SEED",
    "MAX_STEPS",
    "PRESETS",
    "SCENARIO_FILE",
    "ExperimentConfig",
    "config_from_toml",
    "config_to_toml",
    "parse_overrides",
    "preset",
    "with_overrides",
]

MAX_STEPS = 100_000_000
"""Steps per run: 100 × the paper's; a run keeps 11 bytes per step (about 1.1 GB at the limit)."""
MAX_RUNS = 10_000
"""Runs per agent."""
MAX_SEED = 2**63 - 1
"""The largest root seed (a TOML integer is 64-bit)."""
FORMAT = 2
"""The layout of ``config.toml``: 2 holds each agent's whole configuration."""
SCENARIO_FILE = "scenario.toml"
"""An experiment folder's own copy of its world, beside its ``config.toml``."""
INIT_DIR = "init"
"""An experiment folder's own copies of the agents its runs start from (``init_from``)."""


@dataclass(frozen=True)
class ExperimentConfig:
    """A whole experiment: every run is ``(this config, agent, run index)``."""

    scenario: str = "two_rooms"
    """Bundled scenario name or path to a scenario file."""
    backend: Backend = Backend.PYMUNK
    """Physics backend."""
    agents: tuple[AgentKind, ...] = ("acquire", "primitive")  # type: ignore[assignment]
    """The agents, each run ``runs`` times: kinds, or registered names and agent files, which
    are resolved to kinds at construction."""
    runs: int = 30
    """Independent runs per agent."""
    steps: int = 1_000_000
    """Steps per run."""
    seed: int = 0
    """Root seed; run k of every agent gets the k-th seed spawned from it."""
    curve_stride: int = 1000
    """The cumulative-reward curve is sampled every this many steps."""
    init_from: str = ""
    """Trained agents whose macros every run carries (``transfer.carry_macros``): an experiment
    folder run with ``--save-agents`` (run k of agent A carries those of its ``A-k``) or one agent
    file (every run carries its). An experiment folder keeps its own copies (``DIR/init/``)."""
    init_agent: str = ""
    """With a folder ``init_from``: take every run's macros from this agent's runs there."""

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "backend", Backend(self.backend))
        except ValueError:
            raise ConfigError(
                "backend", self.backend, f"must be one of {[b.value for b in Backend]}"
            ) from None
        agents = (self.agents,) if isinstance(self.agents, str | AgentKind) else self.agents
        if not isinstance(agents, tuple | list) or not agents:
            raise ConfigError("agents", self.agents, "name at least one agent")
        kinds = tuple(resolve_agent(a) for a in agents)
        names = [k.name for k in kinds]
        if len(set(names)) != len(names):
            raise ConfigError("agents", names, "lists an agent twice")
        object.__setattr__(self, "agents", kinds)
        for name, hi in (("runs", MAX_RUNS), ("steps", MAX_STEPS), ("curve_stride", MAX_STEPS)):
            check_integer(name, getattr(self, name), 1, hi)
        check_integer("seed", self.seed, 0, MAX_SEED)
        if self.curve_stride > self.steps:
            raise ConfigError("curve_stride", self.curve_stride, f"exceeds steps ({self.steps})")
        load_scenario(self.scenario)  # a bad scenario fails here, before anything runs
        check_text("init_agent", self.init_agent)
        if self.init_agent and not self.init_from:
            raise ConfigError("init_agent", self.init_agent, "needs init_from")
        check_text("init_from", self.init_from)

    @property
    def names(self) -> tuple[str, ...]:
        """The agents' names, in order."""
        return tuple(k.name for k in self.agents)

    def agent(self, name: str) -> AgentKind:
        """The agent called ``name``.

        Raises:
            ConfigError: for a name that is not among this experiment's agents.
        """
        for kind in self.agents:
            if kind.name == name:
                return kind
        raise ConfigError("agent", name, f"is not among this experiment's {list(self.names)}")


PRESETS: dict[str, dict[str, Any]] = {
    # a few minutes on 2 cores: what `make demo` runs
    "quick": {
        "agents": ("acquire", "primitive", "doorway", "scripted"),
        "runs": 6,
        "steps": 100_000,
        "curve_stride": 500,
    },
    # the paper's experiment: 30 runs x 1,000,000 steps per agent, in the paper's configuration
    "paper": {
        "agents": ("acquire-paper", "primitive", "doorway-paper", "scripted"),
        "runs": 30,
        "steps": 1_000_000,
        "curve_stride": 1000,
    },
    # the paper's experiment with the defaults, beside the paper's configuration and the control
    # whose subgoals are never reached
    "improved": {
        "agents": (
            "acquire",
            "acquire-unreachable",
            "acquire-paper",
            "primitive",
            "doorway",
            "doorway-paper",
            "scripted",
        ),
        "runs": 30,
        "steps": 1_000_000,
        "curve_stride": 1000,
    },
}


def preset(name: str) -> ExperimentConfig:
    """The named preset (:data:`PRESETS`: ``quick``, ``paper`` or ``improved``)."""
    if name not in PRESETS:
        raise ConfigError("preset", name, f"must be one of {sorted(PRESETS)}")
    return ExperimentConfig(**PRESETS[name])


def _coerce(name: str, current: object, text: str) -> object:
    """Parse ``text`` as the type of ``current``."""
    try:
        if isinstance(current, bool):
            if text.lower() in ("true", "1", "yes"):
                return True
            if text.lower() in ("false", "0", "no"):
                return False
            raise ValueError
        if isinstance(current, StrEnum):
            return type(current)(text)
        if isinstance(current, str):  # a Literal or a registry name: its config checks it
            return text
        if isinstance(current, int):
            return int(text)
        if isinstance(current, float):
            value = float(text)
            if not math.isfinite(value):
                raise ValueError
            return value
    except ValueError:
        kind = type(current).__name__
        raise ConfigError(f"--set {name}", text, f"is not a valid {kind}") from None
    raise ConfigError(f"--set {name}", text, "cannot be set from the command line")


def parse_overrides(items: list[str]) -> dict[str, str]:
    """``KEY=VALUE`` items as a dict of stripped texts.

    Raises:
        ConfigError: for a malformed item or a key given twice.
    """
    seen: dict[str, str] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError("--set", item, "must be KEY=VALUE")
        if key in seen:
            raise ConfigError(
                f"--set {key}", text, f"is given twice (also as {key}={seen[key]}); give it once"
            )
        seen[key] = text.strip()
    return seen


_PARTS = {
    "learning": {f.name for f in fields(LearningConfig)},
    "discovery": {f.name for f in fields(DiscoveryConfig)},
}
"""Where each ``--set`` key lives: the learning or discovery parameters."""


def _part_of(key: str) -> str:
    for part, keys in _PARTS.items():
        if key in keys:
            return part
    known = sorted(set().union(*_PARTS.values()))
    raise ConfigError("--set", key, f"unknown parameter; known: {known}")


def _override(kind: AgentKind, part: str, changes: dict[str, str]) -> AgentKind:
    """``kind`` with ``changes`` (texts) applied to one of its parts."""
    obj = getattr(kind, part)
    values = {k: _coerce(k, getattr(obj, k), t) for k, t in changes.items()}
    return replace(kind, **{part: replace(obj, **values)})


def with_overrides(config: ExperimentConfig, items: list[str]) -> ExperimentConfig:
    """Apply ``KEY=VALUE`` overrides to every agent that has the parameter (validated).

    Raises:
        ConfigError: for a malformed item, a key given twice, an unknown key, a bad value, or a
            key no agent of the experiment has (a discovery parameter with no acQuire agent).
    """
    by_part: dict[str, dict[str, str]] = {}
    for key, text in parse_overrides(items).items():
        by_part.setdefault(_part_of(key), {})[key] = text
    kinds = list(config.agents)
    for part, changes in by_part.items():
        if not any(getattr(k, part) is not None for k in kinds):
            key = next(iter(changes))
            raise ConfigError(f"--set {key}", changes[key], f"no agent here has {part} parameters")
        try:
            kinds = [_override(k, part, changes) if getattr(k, part) else k for k in kinds]
        except ConfigError as err:
            field = err.field.removeprefix("--set ")
            raise ConfigError(f"--set {field}", err.value, err.problem) from None
    return replace(config, agents=tuple(kinds))


def config_to_toml(config: ExperimentConfig, scenario_file: str | None = None) -> str:
    """The fully resolved config as TOML (``DIR/config.toml``): every agent's every parameter.

    Args:
        scenario_file: written as the ``scenario`` instead of ``config.scenario``: the experiment
            folder's own copy of the world, relative to the config file.
    """
    top: dict[str, Any] = {"format": FORMAT}
    for f in fields(config):
        if f.name != "agents":
            top[f.name] = getattr(config, f.name)
    if scenario_file is not None:
        top["scenario"] = scenario_file
        if config.init_from:  # a folder's config: its own copies
            top["init_from"] = INIT_DIR
    top["agents"] = [kind_to_mapping(k) for k in config.agents]
    return "# acquire-pymunk experiment: the fully resolved configuration\n" + toml_document(top)


def config_from_toml(path: str | Path) -> ExperimentConfig:
    """Read a config written by :func:`config_to_toml` (names the file on any error).

    Its world is always the ``scenario.toml`` beside it (an experiment folder's own copy): a
    config that names another world, or a path, is refused, so a folder is data, never a way to
    make the package open some other file.
    """
    path = Path(path)
    try:
        data = parse_toml(path.read_bytes())
        got = data.pop("format", None)
        if got != FORMAT:
            older = "written by acquire_pymunk 0.1 (a [learning] table for every agent)"
            raise ConfigError(
                "format", got, f"this version reads experiment configs of format {FORMAT}; "
                + (f"one {older} needs acquire_pymunk 0.1 to plot or resume it" if got is None
                   else "this one was written by another version of acquire_pymunk"),
            )  # fmt: skip
        world = data.get("scenario")
        if world != SCENARIO_FILE:
            raise ConfigError(
                "scenario", world, f"an experiment's world is the {SCENARIO_FILE} beside its config"
            )
        beside = path.parent / SCENARIO_FILE
        if not beside.is_file():
            raise ConfigError("scenario", str(beside), "is missing: the folder has no world")
        data["scenario"] = str(beside)
        if data.get("init_from", "") not in ("", INIT_DIR):
            raise ConfigError(
                "init_from",
                data["init_from"],
                f"an experiment's trained agents are its {INIT_DIR}/",
            )
        if data.get("init_from"):
            data["init_from"] = str(path.parent / INIT_DIR)
        agents = data.pop("agents", None)
        if not isinstance(agents, list) or not agents:
            raise ConfigError("agents", agents, "list the agents as [[agents]] tables")
        kinds = tuple(_kind(a, i) for i, a in enumerate(agents))
        return ExperimentConfig(**data, agents=kinds)
    except ConfigError as err:
        raise err.at(str(path)) from None
    except (ValueError, TypeError, OSError) as err:  # parse_toml's, a bad key, the file's
        raise ConfigError(
            "", str(path), f"not a valid experiment config: {err}", str(path)
        ) from None


def _kind(data: object, i: int) -> AgentKind:
    try:
        return kind_from_mapping(data)
    except ConfigError as err:
        raise err.within(f"agents[{i}]") from None
