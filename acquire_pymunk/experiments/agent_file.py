"""Agent files: an agent kind as TOML, what ``agents show`` prints and ``--agent FILE.toml`` runs.

::

    name = "acquire-slow"          # optional: the file's stem
    agent = "acquire"              # the class (AGENT_CLASSES)
    description = "acQuire-macros with a smaller step size"

    [learning]                     # keys left out take the defaults of this version
    alpha = 0.02

    [discovery]
    k = 10

The same tables describe each agent of an experiment's ``config.toml``, which holds every key.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from acquire_pymunk._checks import config_from_mapping, config_to_mapping
from acquire_pymunk._toml import parse_toml, toml_document
from acquire_pymunk._version import package_version
from acquire_pymunk.discovery.config import DiscoveryConfig
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments.registry import AgentKind, agent_kind
from acquire_pymunk.learning.config import LearningConfig

__all__ = [
    "agent_file_text",
    "kind_from_mapping",
    "kind_to_mapping",
    "read_agent_file",
    "resolve_agent",
]

_KEYS = ("name", "agent", "description", "role", "colour", "learning", "discovery")


def kind_to_mapping(kind: AgentKind) -> dict[str, Any]:
    """Every field of ``kind``, its configurations as tables."""
    out: dict[str, Any] = {
        "name": kind.name,
        "agent": kind.agent,
        "description": kind.description,
        "role": kind.role,
        "colour": kind.colour,
    }
    for part in ("learning", "discovery"):
        value = getattr(kind, part)
        if value is not None:
            out[part] = config_to_mapping(value)
    return out


def kind_from_mapping(data: object, default_name: str | None = None) -> AgentKind:
    """An agent kind from its tables (``kind_to_mapping``'s, or a file's with keys left out).

    Raises:
        ConfigError: naming the key, for an unknown key, class or value.
    """
    if not isinstance(data, dict):
        raise ConfigError("", data, "an agent must be a table")
    unknown = sorted(set(data) - set(_KEYS))
    if unknown:
        raise ConfigError(unknown[0], data[unknown[0]], f"unknown key; known: {list(_KEYS)}")
    if "agent" not in data:
        raise ConfigError("agent", None, 'name the agent\'s class (e.g. agent = "acquire")')
    fields: dict[str, Any] = {
        k: data[k] for k in ("agent", "description", "role", "colour") if k in data
    }
    fields["name"] = data.get("name", default_name)
    if "learning" in data:
        fields["learning"] = config_from_mapping(LearningConfig, data["learning"], "learning")
    if "discovery" in data:
        fields["discovery"] = config_from_mapping(DiscoveryConfig, data["discovery"], "discovery")
    try:
        return AgentKind(**fields)
    except ValueError as err:  # a bad role
        if isinstance(err, ConfigError):
            raise
        raise ConfigError("role", data.get("role"), str(err)) from None


def agent_file_text(kind: AgentKind) -> str:
    """``kind`` as an agent file, every key written out."""
    header = (
        f"# acquire-pymunk agent kind {kind.name!r} (acquire_pymunk {package_version()}):\n"
        "# run it with --agent FILE.toml; a copy with other values is a variant\n"
    )
    return header + toml_document(kind_to_mapping(kind))


def read_agent_file(path: str | Path) -> AgentKind:
    """The agent kind an agent file describes (named by its ``name`` key, else the file's stem).

    Raises:
        ConfigError: naming the file, the key and the value.
    """
    path = Path(path)
    try:
        data = parse_toml(path.read_bytes())
        return kind_from_mapping(data, default_name=path.stem)
    except ConfigError as err:
        raise err.at(str(path)) from None
    except (ValueError, OSError) as err:
        raise ConfigError("", str(path), f"not a readable agent file: {err}", str(path)) from None


def resolve_agent(spec: object) -> AgentKind:
    """An agent kind from what ``--agent`` or a config gives: a kind, a registered name, or the
    path of an agent file (``.toml``)."""
    if isinstance(spec, AgentKind):
        return spec
    if isinstance(spec, str | Path) and str(spec).endswith(".toml"):
        return read_agent_file(spec)
    if isinstance(spec, str):
        return agent_kind(spec)
    raise ConfigError("agents", spec, "must be an agent name or an agent file (.toml)")
