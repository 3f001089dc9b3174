"""Checks of configuration values, each a ``ConfigError`` naming the field and the value.

>>> from typing import Literal
>>> check_choice("macro_values", "smdp", Literal["smdp", "intra_option"])
0
>>> check_number("alpha", 0.0, 0.0, 1.0, low_open=True)
Traceback (most recent call last):
...
acquire_pymunk.errors.ConfigError: alpha = 0.0: must lie in (0.0, 1.0]
"""

from __future__ import annotations

import dataclasses
import math
import unicodedata
from typing import Any, get_args

from acquire_pymunk.errors import ConfigError

__all__ = [
    "check_choice",
    "check_flag",
    "check_integer",
    "check_number",
    "check_text",
    "config_from_mapping",
    "config_to_mapping",
]


def check_choice(field: str, value: object, literal: Any) -> int:
    """The code of ``value`` for a switch of type ``literal``: its position among the values.

    Raises:
        ConfigError: for a value the Literal does not list (never a silent fallback).
    """
    allowed = get_args(literal)
    if isinstance(value, str) and value in allowed:
        return allowed.index(value)
    raise ConfigError(field, value, f"must be one of {list(allowed)}")


def check_number(
    field: str,
    value: object,
    low: float = -math.inf,
    high: float = math.inf,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> None:
    """A finite real number (not a bool) in ``[low, high]``, ends open where asked."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(field, value, "must be a finite number")
    above = low < value if low_open else low <= value
    below = value < high if high_open else value <= high
    if not (above and below):
        if high == math.inf:
            raise ConfigError(field, value, f"must be {'>' if low_open else '>='} {low:g}")
        lb, rb = "(" if low_open else "[", ")" if high_open else "]"
        raise ConfigError(field, value, f"must lie in {lb}{low}, {high}{rb}")


def check_integer(field: str, value: object, low: int, high: int) -> None:
    """An integer (not a bool) in ``[low, high]``."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ConfigError(field, value, f"must be an integer in [{low:,}, {high:,}]")


def check_text(field: str, value: object, *, empty: bool = True) -> None:
    """A string with no control characters (a name or description written to files that must
    read back)."""
    if not isinstance(value, str) or (not empty and not value):
        raise ConfigError(field, value, "must be a " + ("string" if empty else "non-empty string"))
    if any(unicodedata.category(c) == "Cc" for c in value):
        raise ConfigError(field, value, "must not hold control characters (newlines, tabs, …)")


def check_flag(field: str, value: object) -> None:
    """``True`` or ``False``."""
    if not isinstance(value, bool):
        raise ConfigError(field, value, "must be true or false")


def config_from_mapping(cls: type, data: object, where: str = "") -> Any:
    """A frozen config dataclass ``cls`` from a mapping (read from TOML), nested ones too.

    Keys left out take the dataclass's defaults; an unknown key, or a value of the wrong shape,
    is a ``ConfigError`` naming its dotted field.
    """
    if not isinstance(data, dict):
        raise ConfigError(where, data, "must be a table")
    known = {f.name: f for f in dataclasses.fields(cls)}
    values: dict[str, Any] = {}
    for key, value in data.items():
        field = f"{where}.{key}" if where else key
        if key not in known:
            raise ConfigError(field, value, f"unknown key; known: {sorted(known)}")
        default = known[key].default_factory  # type: ignore[misc]
        nested = default() if callable(default) else known[key].default
        if dataclasses.is_dataclass(nested):
            value = config_from_mapping(type(nested), value, field)
        elif isinstance(value, list):
            value = tuple(value)
        values[key] = value
    try:
        return cls(**values)
    except ConfigError as err:
        raise (err.within(where) if where else err) from None


def config_to_mapping(obj: Any) -> dict[str, Any]:
    """Every field of a config dataclass, nested ones as mappings (for TOML); a field that is
    ``None`` is left out (TOML has no null: every such field defaults to ``None``, so reading the
    mapping back gives it again)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if value is None:
            continue
        out[f.name] = config_to_mapping(value) if dataclasses.is_dataclass(value) else value
    return out
