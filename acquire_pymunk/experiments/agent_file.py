"""Agent files: an agent kind as TOML, what ``agents show`` prints and ``--agent FILE.toml`` runs.

A file is absolute: it holds every key of its kind, so that it means the same whatever the
defaults of a later version::

    agent = "acquire"              # the class (AGENT_CLASSES); the file's stem names it
    description = "a variant of acquire: k = 10"
    role = "discovers"
    colour = "#d62828"

    [learning]                     # every key (``agents show KIND`` writes them all)
    alpha = 0.05
    ...

    [discovery]
    k = 10
    ...

A file that lacks a key is refused, naming the keys, unless it says ``extends = "KIND"``: then
the registered kind's values fill the rest (and an experiment's ``config.toml`` records the
whole result). The same tables describe each agent of an experiment's ``config.toml``, which
holds every key.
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
    "missing_keys",
    "read_agent_file",
    "resolve_agent",
]

_KEYS = ("name", "extends", "agent", "description", "role", "colour", "learning", "discovery")
RETIRED: dict[tuple[str, str], object] = {
    ("learning", "macro_off_policy"): True,
    ("learning", "doorway_initiation"): "room",
    ("discovery", "progress_entries"): "heading_free",
    ("discovery", "progress_choice"): "consistent",
    ("discovery", "progress_spread"): "any",
    ("discovery", "progress_room_start"): "outside",
    ("learning", "macro_initial_value"): None,
    ("discovery", "auto"): {
        "min_excess_support": 0.3,
        "prune_every": 1000,
        "prune_min_executions": 20,
        "prune_min_success": 0.25,
        "prune_age": 50_000,
        "prune_min_greedy": 0.002,
    },
}
"""Keys that left the package (measured no gain), each with the value that is now its only
behaviour: a folder's config or an agent file written before reads as it did where it holds that
value (a table: the values it holds), and is refused, naming the key, where it holds another.
``macro_initial_value``'s only behaviour is unset (the primitives' initial value), which a
file wrote by leaving it out; the ``auto`` filter's thresholds are now the filter's own
(``filters.AutoFilterConfig``)."""
ADDED: dict[tuple[str, str], object] = {
    ("learning", "trace_decay"): 0.0,
}
"""Keys added since complete files were first written, each with the value that is the behaviour
from before it: a file, folder or tuning written before it reads as that value (never as a
later default)."""
_TOP = ("agent", "description", "role", "colour")
"""The keys every complete file holds (``name`` is the file's stem unless it says otherwise)."""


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


def kind_from_mapping(
    data: object, default_name: str | None = None, complete: bool = False
) -> AgentKind:
    """An agent kind from its tables (``kind_to_mapping``'s, or a file's).

    Args:
        data: the tables.
        default_name: the name unless the tables give one (an agent file's stem).
        complete: every key must be there (an agent file), unless ``extends`` names a kind
            whose values fill the rest; else keys left out take the defaults (an experiment's
            ``config.toml``, which this version writes whole).

    Raises:
        ConfigError: naming the key, for an unknown key, class or value, or the keys missing.
    """
    if not isinstance(data, dict):
        raise ConfigError("", data, "an agent must be a table")
    data = _with_added(_without_retired(data))
    unknown = sorted(set(data) - set(_KEYS))
    if unknown:
        raise ConfigError(unknown[0], data[unknown[0]], f"unknown key; known: {list(_KEYS)}")
    base = _extended(data)
    if "agent" not in data and base is None:
        raise ConfigError("agent", None, 'name the agent\'s class (e.g. agent = "acquire")')
    fields: dict[str, Any] = dict(kind_to_mapping(base)) if base is not None else {}
    fields.pop("name", None)
    fields.update({k: data[k] for k in _TOP if k in data})
    fields["name"] = data.get("name", default_name)
    for part, cls in (("learning", LearningConfig), ("discovery", DiscoveryConfig)):
        table = _merged(fields.get(part), data.get(part)) if part in data else fields.get(part)
        if table is not None:
            fields[part] = config_from_mapping(cls, table, part)
        else:
            fields.pop(part, None)
    try:
        kind = AgentKind(**fields)
    except ValueError as err:  # a bad role
        if isinstance(err, ConfigError):
            raise
        raise ConfigError("role", data.get("role"), str(err)) from None
    if base is None and complete:  # every value is good: is every key there?
        _refuse_missing(data)
    return kind


def _with_added(data: dict) -> dict:
    """``data`` with the added keys it lacks at their value from before them (:data:`ADDED`)."""
    out = dict(data)
    for (part, key), before in ADDED.items():
        table = out.get(part)
        if isinstance(table, dict) and key not in table:
            out[part] = {**table, key: before}
    return out


def _without_retired(data: dict) -> dict:
    """``data`` without the retired keys it holds at their only value (:data:`RETIRED`).

    Raises:
        ConfigError: for a retired key at another value.
    """
    out = dict(data)
    for (part, key), only in RETIRED.items():
        table = out.get(part)
        if not isinstance(table, dict) or key not in table:
            continue
        if not _holds_only(table[key], only):
            raise ConfigError(f"{part}.{key}", table[key], f"left the package (measured no gain; "
                              f"its only behaviour now is {only!r}): this agent needs an older "
                              "acquire_pymunk")  # fmt: skip
        out[part] = {k: v for k, v in table.items() if k != key}
    return out


def _holds_only(value: object, only: object) -> bool:
    """Whether a retired key's ``value`` is its ``only`` one (a table: each value it holds)."""
    if isinstance(value, dict) and isinstance(only, dict):
        return all(k in only and _holds_only(v, only[k]) for k, v in value.items())
    return value == only


def _extended(data: dict) -> AgentKind | None:
    """The registered kind a file ``extends`` (its class must be the file's, if it names one)."""
    name = data.get("extends")
    if name is None:
        return None
    if not isinstance(name, str):
        raise ConfigError("extends", name, "must name a registered kind")
    base = agent_kind(name)
    if "agent" in data and data["agent"] != base.agent:
        raise ConfigError("agent", data["agent"], f"differs from the class of {name!r} "
                          f"({base.agent!r})")  # fmt: skip
    return base


def _merged(base: dict | None, table: object) -> object:
    """A file's table over its base's (nested tables too)."""
    if not isinstance(base, dict) or not isinstance(table, dict):
        return table
    out = dict(base)
    for k, v in table.items():
        out[k] = _merged(base.get(k), v) if isinstance(v, dict) else v
    return out


def missing_keys(data: dict) -> list[str]:
    """The keys a complete agent file of ``data``'s class holds that ``data`` lacks."""
    from acquire_pymunk.experiments.registry import agent_class

    missing = [k for k in _TOP if k not in data]
    if not isinstance(data.get("agent"), str):
        return missing
    cls = agent_class(data["agent"])
    for part, wanted, config in (("learning", cls.learns, LearningConfig()),
                                 ("discovery", cls.discovers, DiscoveryConfig())):  # fmt: skip
        if wanted:
            missing += _missing_in(config_to_mapping(config), data.get(part), part)
    return missing


def _missing_in(full: dict, table: object, where: str) -> list[str]:
    if not isinstance(table, dict):
        return [where]
    out = []
    for k, v in full.items():
        if isinstance(v, dict):
            out += _missing_in(v, table.get(k), f"{where}.{k}")
        elif k not in table:
            out.append(f"{where}.{k}")
    return out


def _refuse_missing(data: dict) -> None:
    missing = missing_keys(data)
    if missing:
        shown = ", ".join(missing[:6]) + (f" (and {len(missing) - 6} more)" if len(missing) > 6
                                          else "")  # fmt: skip
        raise ConfigError("", shown, f"an agent file holds every key; it lacks {shown}: give "
                          "them, or extends = \"KIND\" to take the rest from a kind")  # fmt: skip


def agent_file_text(kind: AgentKind, variant: bool = False) -> str:
    """``kind`` as an agent file, every key written out; with ``variant`` (``agents show``),
    without its name (a copy's stem names it) and with a description saying whose variant it
    is."""
    header = (
        f"# acquire-pymunk agent kind {kind.name!r} (acquire_pymunk {package_version()}):\n"
        "# run it with --agent FILE.toml; a copy with other values is a variant\n"
    )
    data = kind_to_mapping(kind)
    if variant:
        del data["name"]
        data["description"] = f"a variant of {kind.name} ({kind.description})"
    return header + toml_document(data)


def read_agent_file(path: str | Path) -> AgentKind:
    """The agent kind an agent file describes (named by its ``name`` key, else the file's stem).

    Raises:
        ConfigError: naming the file, the key and the value.
    """
    path = Path(path)
    try:
        data = parse_toml(path.read_bytes())
        return kind_from_mapping(data, default_name=path.stem, complete=True)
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
