"""What a field of a saved object may hold: the types the agent format decodes, and nothing else.

A spec reads one node of a file's JSON graph (:meth:`Spec.read`, through the decoder, which
resolves shared objects) and checks a value already read (:meth:`Spec.holds`, for a second
reference to a shared object). Every spec bounds what it accepts: integers fit an int64, strings
and sequences have a longest length, arrays have one of the listed dtypes and a fixed number of
dimensions. Values (ranges, shapes that must agree with other fields) are the checks' job
(``saving.checks``), run before any compiled code sees the object.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from acquire_pymunk.saving.graph import Decoder

__all__ = [
    "ANY_INT",
    "BOOL",
    "FLOAT",
    "GENERATOR",
    "NONE",
    "PLAIN",
    "STR",
    "Arr",
    "BitGen",
    "Damaged",
    "Int",
    "Map",
    "Obj",
    "Opt",
    "Seq",
    "Spec",
    "Str",
]

MAX_ITEMS = 10_000_000
"""The longest sequence or mapping a field may hold."""
MAX_TEXT = 10_000
"""The longest string a field may hold."""
_INT64 = (-(2**63), 2**63 - 1)


class Damaged(ValueError):
    """A saved object that is not what its class may hold: ``where`` names the field."""

    def __init__(self, where: str, why: str) -> None:
        self.where, self.why = where, why
        super().__init__(f"{where}: {why}")


def _node_tag(node: Any) -> str | None:
    return node.get("@") if isinstance(node, dict) else None


class Spec:
    """One field's type (see the module)."""

    def read(self, dec: Decoder, node: Any, where: str) -> Any:
        raise NotImplementedError

    def holds(self, value: Any) -> bool:
        """Whether ``value`` (a shared object read before) is of this spec."""
        raise NotImplementedError


@dataclass(frozen=True)
class Int(Spec):
    """An integer (not a bool) in ``[low, high]``."""

    low: int = _INT64[0]
    high: int = _INT64[1]

    def read(self, dec: Decoder, node: Any, where: str) -> Any:
        value = dec.scalar(node, where) if _node_tag(node) == "scalar" else node
        if not self.holds(value):
            raise Damaged(where, f"{_shown(value)} is not an integer in [{self.low}, {self.high}]")
        return value

    def holds(self, value: Any) -> bool:
        ok = isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)
        return ok and self.low <= int(value) <= self.high


@dataclass(frozen=True)
class _Float(Spec):
    def read(self, dec: Decoder, node: Any, where: str) -> Any:
        tag = _node_tag(node)
        if tag == "float":  # a non-finite float, as its repr
            text = node.get("v")
            if text not in ("inf", "-inf", "nan"):
                raise Damaged(where, f"{_shown(text)} is not a float")
            return float(text)
        value = dec.scalar(node, where) if tag == "scalar" else node
        if isinstance(value, int) and not isinstance(value, bool) and abs(value) < 2**1023:
            value = float(value)
        if not self.holds(value):
            raise Damaged(where, f"{_shown(value)} is not a number")
        return value

    def holds(self, value: Any) -> bool:
        return isinstance(value, float | np.floating)


@dataclass(frozen=True)
class _Bool(Spec):
    def read(self, dec: Decoder, node: Any, where: str) -> Any:
        value = dec.scalar(node, where) if _node_tag(node) == "scalar" else node
        if not self.holds(value):
            raise Damaged(where, f"{_shown(value)} is not true or false")
        return value

    def holds(self, value: Any) -> bool:
        return isinstance(value, bool | np.bool_)


@dataclass(frozen=True)
class _None(Spec):
    def read(self, dec: Decoder, node: Any, where: str) -> Any:
        if node is not None:
            raise Damaged(where, f"{_shown(node)} is not null")

    def holds(self, value: Any) -> bool:
        return value is None


@dataclass(frozen=True)
class Str(Spec):
    """A string of at most ``longest`` characters."""

    longest: int = MAX_TEXT

    def read(self, dec: Decoder, node: Any, where: str) -> Any:
        if not self.holds(node):
            raise Damaged(where, f"{_shown(node)} is not a string of {self.longest} characters")
        return node

    def holds(self, value: Any) -> bool:
        return isinstance(value, str) and len(value) <= self.longest


@dataclass(frozen=True)
class Opt(Spec):
    """``None`` or a value of ``spec``."""

    spec: Spec

    def read(self, dec: Decoder, node: Any, where: str) -> Any:
        return None if node is None else dec.read(node, self.spec, where)

    def holds(self, value: Any) -> bool:
        return value is None or self.spec.holds(value)


@dataclass(frozen=True)
class Arr(Spec):
    """A NumPy array of one of ``dtypes`` (their ``str``, e.g. ``"<i8"``) with ``ndim`` axes."""

    dtypes: tuple[str, ...]
    ndim: int

    def read(self, dec: Decoder, node: Any, where: str) -> Any:
        if _node_tag(node) not in ("array", "rows"):
            raise Damaged(where, f"{_shown(node)} is not an array")
        value = dec.new(node, where)
        if not self.holds(value):
            raise Damaged(where, f"holds a {value.dtype.str} array of {value.ndim} axes, not a "
                                 f"{'/'.join(self.dtypes)} array of {self.ndim}")  # fmt: skip
        return value

    def holds(self, value: Any) -> bool:
        return (
            type(value) is np.ndarray and value.dtype.str in self.dtypes and value.ndim == self.ndim
        )


@dataclass(frozen=True)
class Seq(Spec):
    """A ``kind`` (``list``, ``tuple``, ``set``, ``frozenset`` or ``deque``) of ``item``."""

    kind: str
    item: Spec
    longest: int = MAX_ITEMS

    def read(self, dec: Decoder, node: Any, where: str) -> Any:
        if _node_tag(node) != self.kind or not isinstance(node.get("v"), list):
            raise Damaged(where, f"{_shown(node)} is not a {self.kind}")
        if len(node["v"]) > self.longest:
            raise Damaged(where, f"holds {len(node['v']):,} items (at most {self.longest:,})")
        return dec.new(node, where, self.item)

    def holds(self, value: Any) -> bool:
        return type(value).__name__ == self.kind and all(self.item.holds(x) for x in value)


@dataclass(frozen=True)
class Map(Spec):
    """A ``dict`` of ``key`` to ``value``."""

    key: Spec
    value: Spec

    def read(self, dec: Decoder, node: Any, where: str) -> Any:
        if _node_tag(node) != "dict" or not isinstance(node.get("v"), list):
            raise Damaged(where, f"{_shown(node)} is not a mapping")
        if len(node["v"]) > MAX_ITEMS:
            raise Damaged(where, f"holds {len(node['v']):,} items (at most {MAX_ITEMS:,})")
        return dec.new(node, where, (self.key, self.value))

    def holds(self, value: Any) -> bool:
        return type(value) is dict and all(
            self.key.holds(k) and self.value.holds(v) for k, v in value.items()
        )


@dataclass(frozen=True)
class Obj(Spec):
    """An object of exactly one of ``classes`` (each in the agent format's closed set)."""

    classes: tuple[type, ...]

    def read(self, dec: Decoder, node: Any, where: str) -> Any:
        if _node_tag(node) not in ("object", "record"):
            raise Damaged(where, f"{_shown(node)} is not an object")
        return dec.new(node, where, self.classes)

    def holds(self, value: Any) -> bool:
        return type(value) in self.classes


@dataclass(frozen=True)
class BitGen(Spec):
    """A NumPy bit generator of one of the 64-bit kinds."""

    def read(self, dec: Decoder, node: Any, where: str) -> Any:
        if _node_tag(node) != "bitgen":
            raise Damaged(where, f"{_shown(node)} is not a bit generator")
        return dec.new(node, where)

    def holds(self, value: Any) -> bool:
        return isinstance(value, np.random.BitGenerator)


@dataclass(frozen=True)
class _Generator(Spec):
    def read(self, dec: Decoder, node: Any, where: str) -> Any:
        if _node_tag(node) != "generator":
            raise Damaged(where, f"{_shown(node)} is not a random generator")
        return dec.new(node, where)

    def holds(self, value: Any) -> bool:
        return type(value) is np.random.Generator


@dataclass(frozen=True)
class _Plain(Spec):
    """JSON data: numbers, strings, flags, null, and lists of them (a macro's notes)."""

    depth: int = 4

    def read(self, dec: Decoder, node: Any, where: str) -> Any:
        tag = _node_tag(node)
        if tag in ("float", "scalar"):
            return FLOAT.read(dec, node, where) if tag == "float" else dec.scalar(node, where)
        if tag == "list" and self.depth > 0:
            return Seq("list", _Plain(self.depth - 1), 100_000).read(dec, node, where)
        if node is None or isinstance(node, bool | str | int | float):
            if isinstance(node, str) and len(node) > MAX_TEXT:
                raise Damaged(where, f"a string of {len(node):,} characters")
            if isinstance(node, int) and not _INT64[0] <= node <= _INT64[1]:
                raise Damaged(where, f"{_shown(node)} does not fit an int64")
            return node
        raise Damaged(where, f"{_shown(node)} is not plain data")

    def holds(self, value: Any) -> bool:
        return False  # plain data is never shared


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:59] + "…"


ANY_INT = Int()
FLOAT = _Float()
BOOL = _Bool()
NONE = _None()
STR = Str()
PLAIN = _Plain()
GENERATOR = _Generator()
