"""The one TOML writer of the package: plain values on one line, tables and arrays of tables.

Scenario files and experiment configs are read by people, so short arrays stay on one line
(``min = [0.0, 0.0]``), which TOML libraries that write arrays one item a line do not do.

>>> print(toml_document({"name": "w", "rooms": [{"min": (0.0, 0.0)}], "robot": {"radius": 0.5}}))
name = "w"
<BLANKLINE>
[[rooms]]
min = [0.0, 0.0]
<BLANKLINE>
[robot]
radius = 0.5
<BLANKLINE>
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from enum import Enum
from typing import Any

__all__ = ["MAX_TOML_BYTES", "parse_toml", "toml_document", "toml_value"]

MAX_TOML_BYTES = 10_000_000
"""The largest TOML file read (a scenario, an agent file or a config is a few kilobytes)."""


def parse_toml(raw: bytes) -> dict[str, Any]:
    """The TOML document in ``raw`` (a byte-order mark allowed).

    Raises:
        ValueError: with one line for any problem: too large, not UTF-8, not TOML, nested too
            deeply for the parser.
    """
    if len(raw) > MAX_TOML_BYTES:
        raise ValueError(f"{len(raw):,} bytes; a TOML file here is at most {MAX_TOML_BYTES:,}")
    try:
        # a byte-order mark (as some Windows editors write) is not part of the TOML
        return tomllib.loads(raw.decode("utf-8-sig"))
    except UnicodeDecodeError as err:
        raise ValueError(f"not UTF-8 text ({err.reason} at byte {err.start})") from None
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"not valid TOML: {err}") from None
    except RecursionError:
        raise ValueError("not valid TOML here: nested too deeply") from None


def toml_value(value: object) -> str:
    """One TOML value: bool, int, finite float, string, enum (its value) or an array of these."""
    if isinstance(value, Enum):
        value = value.value
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"TOML has no value for {value!r} here")
        return repr(value)
    if isinstance(value, str):
        escaped = value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
        return f'"{escaped}"'
    if isinstance(value, tuple | list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} as a TOML value")


def _is_table_array(value: object) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, Mapping) for v in value)


def toml_document(data: Mapping[str, object]) -> str:
    """A TOML document: top-level values first, then tables and arrays of tables, nested ones
    under dotted headers (``[agents.learning]`` after the ``[[agents]]`` it belongs to)."""
    return "\n".join(_table(data, "")) + "\n"


def _table(data: Mapping[str, object], prefix: str) -> list[str]:
    lines = [f"{k} = {toml_value(v)}" for k, v in data.items() if not _nested(v)]
    for key, value in data.items():
        path = f"{prefix}{key}"
        if _is_table_array(value):
            for table in value:
                lines += ["", f"[[{path}]]", *_table(table, f"{path}.")]
        elif isinstance(value, Mapping):
            lines += ["", f"[{path}]", *_table(value, f"{path}.")]
    return lines


def _nested(value: object) -> bool:
    return isinstance(value, Mapping) or _is_table_array(value)
