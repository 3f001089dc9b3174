"""Experiment configuration: what to run, presets, ``--set KEY=VALUE`` overrides, TOML round trip.

>>> cfg = preset("quick")
>>> cfg.runs, cfg.steps, cfg.agents
(6, 100000, ('acquire', 'primitive', 'doorway', 'scripted'))
>>> with_overrides(cfg, ["alpha=0.1", "max_macros=5"]).learning.alpha
0.1
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from enum import StrEnum
from pathlib import Path
from typing import Any

from acquire_pymunk._toml import toml_document
from acquire_pymunk.backends import Backend
from acquire_pymunk.discovery.filters import DiscoveryConfig
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments.registry import PAPER_DISCOVERY, PAPER_LEARNING, agent_spec
from acquire_pymunk.learning.agents import LearningConfig
from acquire_pymunk.scenario import load_scenario

__all__ = [
    "MAX_RUNS",
    "MAX_SEED",
    "MAX_STEPS",
    "PRESETS",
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


@dataclass(frozen=True)
class ExperimentConfig:
    """A whole experiment: every run is ``(this config, agent, run index)``."""

    scenario: str = "two_rooms"
    """Bundled scenario name or path to a scenario file."""
    backend: Backend = Backend.PYMUNK
    """Physics backend."""
    agents: tuple[str, ...] = ("acquire", "primitive")
    """Agents to run, each ``runs`` times: names in :data:`~.registry.AGENT_KINDS`."""
    runs: int = 30
    """Independent runs per agent."""
    steps: int = 1_000_000
    """Steps per run."""
    seed: int = 0
    """Root seed; run k of every agent gets the k-th seed spawned from it."""
    curve_stride: int = 1000
    """The cumulative-reward curve is sampled every this many steps."""
    learning: LearningConfig = field(default_factory=LearningConfig)
    discovery: DiscoveryConfig = field(default_factory=DiscoveryConfig)

    def __post_init__(self) -> None:
        object.__setattr__(self, "backend", _enum(Backend, "backend", self.backend))
        if isinstance(self.agents, str):
            object.__setattr__(self, "agents", (self.agents,))
        if not isinstance(self.agents, tuple | list):
            raise ConfigError("agents", self.agents, "must be a list of agent names")
        agents = tuple(agent_spec(a).name for a in self.agents)
        if not agents:
            raise ConfigError("agents", self.agents, "name at least one agent")
        if len(set(agents)) != len(agents):
            raise ConfigError("agents", list(agents), "lists an agent twice")
        object.__setattr__(self, "agents", agents)
        for name, hi in (("runs", MAX_RUNS), ("steps", MAX_STEPS), ("curve_stride", MAX_STEPS)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= hi:
                raise ConfigError(name, v, f"must be an integer in [1, {hi:,}]")
        seed = self.seed
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
            raise ConfigError("seed", seed, f"must be an integer in [0, {MAX_SEED}]")
        if self.curve_stride > self.steps:
            raise ConfigError("curve_stride", self.curve_stride, f"exceeds steps ({self.steps})")
        load_scenario(self.scenario)  # a bad scenario fails here, before anything runs

    @property
    def filter(self) -> str:
        """The acQuire agent's filter."""
        return self.discovery.filter


PRESETS: dict[str, dict[str, Any]] = {
    # a few minutes on 2 cores: what `make demo` runs
    "quick": {
        "agents": ("acquire", "primitive", "doorway", "scripted"),
        "runs": 6,
        "steps": 100_000,
        "curve_stride": 500,
    },
    # the paper's experiment (SPEC §8): 30 runs x 1,000,000 steps per agent, in the paper's
    # configuration (the macro levers of issue 12 as the paper has them)
    "paper": {
        "agents": ("acquire", "primitive", "doorway", "scripted"),
        "runs": 30,
        "steps": 1_000_000,
        "curve_stride": 1000,
        "learning": LearningConfig(**PAPER_LEARNING),
        "discovery": DiscoveryConfig(**PAPER_DISCOVERY),
    },
    # the paper's experiment with the improved defaults, beside the paper's configuration and
    # the control whose subgoals are never reached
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


def _enum(kind: type[StrEnum], name: str, value: object) -> Any:
    try:
        return kind(value)
    except ValueError:
        allowed = ", ".join(repr(k.value) for k in kind)
        raise ConfigError(name, value, f"must be one of {allowed}") from None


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
        if isinstance(current, str):  # a registry name: its config checks it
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


def with_overrides(config: ExperimentConfig, items: list[str]) -> ExperimentConfig:
    """Apply ``KEY=VALUE`` overrides to the learning or discovery parameters (validated).

    Raises:
        ConfigError: for a malformed item, a key given twice, an unknown key or a bad value.
    """
    learning = {f.name for f in fields(LearningConfig)}
    discovery = {f.name for f in fields(DiscoveryConfig)}
    lchanges: dict[str, object] = {}
    dchanges: dict[str, object] = {}
    for key, text in parse_overrides(items).items():
        if key in learning:
            lchanges[key] = _coerce(key, getattr(config.learning, key), text)
        elif key in discovery:
            dchanges[key] = _coerce(key, getattr(config.discovery, key), text)
        else:
            raise ConfigError(
                "--set", key, f"unknown parameter; known: {sorted(learning | discovery)}"
            )
    try:
        return replace(
            config,
            learning=replace(config.learning, **lchanges),
            discovery=replace(config.discovery, **dchanges),
        )
    except ConfigError as err:
        raise ConfigError(f"--set {err.field}", err.value, err.problem) from None


def config_to_toml(config: ExperimentConfig, scenario_file: str | None = None) -> str:
    """The fully resolved config as TOML (``DIR/config.toml``).

    Args:
        scenario_file: written as the ``scenario`` instead of ``config.scenario``: the experiment
            folder's own copy of the world, relative to the config file.
    """
    top: dict[str, Any] = {}
    for f in fields(config):
        if f.name not in ("learning", "discovery"):
            top[f.name] = getattr(config, f.name)
    if scenario_file is not None:
        top["scenario"] = scenario_file
    for part in ("learning", "discovery"):
        obj = getattr(config, part)
        top[part] = {f.name: getattr(obj, f.name) for f in fields(obj)}
    header = "# acquire-pymunk experiment: the fully resolved configuration\n"
    return header + toml_document(top)


def config_from_toml(path: str | Path) -> ExperimentConfig:
    """Read a config written by :func:`config_to_toml` (names the file on any error).

    A relative ``scenario`` path that names a file beside the config is taken from there. A
    macro lever the file does not name (:data:`~.registry.PAPER_LEARNING`,
    :data:`~.registry.PAPER_DISCOVERY`) takes the paper's value: such a file was written before
    the lever existed, when every run had the paper's configuration.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        world = data.get("scenario")
        if isinstance(world, str) and not Path(world).is_absolute():
            # a relative path is relative to the config file (the experiment folder's own world)
            beside = path.parent / world
            if beside.is_file():
                data["scenario"] = str(beside)
        # a file without the macro levers predates them: its runs had the paper's values, not
        # today's defaults (reading them as defaults would let a resume mix configurations)
        learning = LearningConfig(**{**PAPER_LEARNING, **data.pop("learning", {})})
        discovery = DiscoveryConfig(**{**PAPER_DISCOVERY, **data.pop("discovery", {})})
        if "agents" in data:
            data["agents"] = tuple(data["agents"])
        return ExperimentConfig(**data, learning=learning, discovery=discovery)
    except ConfigError as err:
        raise err.at(str(path)) from None
    except (tomllib.TOMLDecodeError, TypeError, OSError) as err:
        raise ConfigError(
            "", str(path), f"not a valid experiment config: {err}", str(path)
        ) from None
