"""An agent's object graph as JSON plus arrays, and back: only the closed set of classes
(``saving.schema``), each read field by field against its spec.

The JSON is a tree of nodes; a node with an ``id`` is an object (an array, a container or an
instance), and ``{"@": "ref", "id": n}`` is a second reference to it, so shared arrays stay
shared. Decoding names no module and imports nothing: a class is looked up by its exact name in
the closed set, and refused otherwise.
"""

from __future__ import annotations

import enum
from collections import deque
from typing import Any

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.saving.npz import MAX_ARRAY_BYTES, array_bytes
from acquire_pymunk.saving.specs import PLAIN, BitGen, Damaged, Map, Spec, Str

__all__ = ["BITGENS", "Decoder", "Encoder", "class_name"]

BITGENS: dict[str, type] = {
    c.__name__: c for c in (np.random.PCG64, np.random.PCG64DXSM, np.random.SFC64, np.random.Philox)
}
"""The bit generators a file may hold (by name)."""
_SCALARS = frozenset(
    np.dtype(t).str for t in (bool, np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16,
                              np.uint32, np.uint64, np.float32, np.float64)
)  # fmt: skip
"""The dtypes of arrays and NumPy scalars a file may hold."""
_CONTAINERS = {"list": list, "tuple": tuple, "set": set, "frozenset": frozenset, "deque": deque}


def class_name(cls: type) -> str:
    """A class's name in a file: its own name (unique in the closed set, and kept when the
    class moves to another module)."""
    return cls.__qualname__


class Encoder:
    """An object graph to JSON plus arrays, keeping shared objects shared."""

    def __init__(self, row_tables: dict[int, np.ndarray] | None = None) -> None:
        from acquire_pymunk.saving.schema import saved_classes

        self.arrays: dict[str, np.ndarray] = {}
        self._classes = saved_classes()
        self._rows = row_tables or {}
        """Tables (by id) of which only some rows are kept, and those rows."""
        self._ids: dict[int, int] = {}
        self._keep: list[Any] = []  # keeps encoded objects alive, so that ids stay unique

    def encode(self, v: Any, where: str) -> Any:
        if v is None or isinstance(v, bool | str):
            return v
        if isinstance(v, int | float) and not isinstance(v, enum.Enum):
            return v if isinstance(v, int) or np.isfinite(v) else {"@": "float", "v": repr(v)}
        if isinstance(v, np.generic):
            return {"@": "scalar", "dtype": v.dtype.str, "v": self.encode(v.item(), where)}
        if id(v) in self._ids:
            return {"@": "ref", "id": self._ids[id(v)]}
        self._ids[id(v)] = n = len(self._ids)
        self._keep.append(v)
        return {"id": n, **self._new(v, where)}

    def _new(self, v: Any, where: str) -> dict:
        if isinstance(v, np.ndarray):
            return self._array(v, where)
        kind = type(v).__name__
        if type(v) in _CONTAINERS.values():
            items = [self.encode(x, f"{where}[{i}]") for i, x in enumerate(v)]
            return {"@": kind, "v": items, **({"maxlen": v.maxlen} if kind == "deque" else {})}
        if type(v) is dict:
            pairs = [[self.encode(k, where), self.encode(x, f"{where}.{k}")] for k, x in v.items()]
            return {"@": "dict", "v": pairs}
        if type(v) in BITGENS.values():
            return {"@": "bitgen", "cls": kind, "state": self.encode(v.state, where)}
        if type(v) is np.random.Generator:
            return {"@": "generator", "bitgen": self.encode(v.bit_generator, where)}
        return self._object(v, where)

    def _array(self, a: np.ndarray, where: str) -> dict:
        if a.dtype.str not in _SCALARS:
            raise ConfigError(where, f"a {a.dtype} array", "cannot be saved")
        key = f"a{len(self.arrays)}"
        rows = self._rows.get(id(a))
        if rows is not None:  # a value table: only the rows in use
            self.arrays[key] = np.ascontiguousarray(a[rows])
            self.arrays[key + "_rows"] = rows
            return {"@": "rows", "k": key, "shape": list(a.shape), "dtype": a.dtype.str}
        self.arrays[key] = np.ascontiguousarray(a)
        return {"@": "array", "k": key}

    def _object(self, v: Any, where: str) -> dict:
        saved = self._classes.get(class_name(type(v)))
        if saved is None or saved.cls is not type(v):
            raise ConfigError(where, type(v).__qualname__, "is not a class the agent format saves")
        state = saved.state_of(v)
        extra = [k for k in state if k not in saved.fields]
        missing = [k for k in saved.fields if k not in state]
        if extra or missing:
            field = f"{where}.{(extra or missing)[0]}"
            why = "is not a field" if extra else "is a field missing from"
            raise ConfigError(field, type(v).__qualname__, f"{why} a saved {type(v).__name__}")
        fields = {k: self.encode(state[k], f"{where}.{k}") for k in saved.fields}
        if saved.build == "record":
            return {"@": "record", "cls": class_name(type(v)), "v": list(fields.values())}
        return {"@": "object", "cls": class_name(type(v)), "v": fields}


class Decoder:
    """JSON plus arrays to the object graph, each node read against the spec of its field."""

    def __init__(self, arrays: dict[str, np.ndarray]) -> None:
        from acquire_pymunk.saving.schema import saved_classes

        self.arrays = arrays
        self._classes = saved_classes()
        self._objects: dict[int, Any] = {}

    def read(self, node: Any, spec: Spec, where: str) -> Any:
        """The value of ``node``, which must be of ``spec`` (a reference: the object it names)."""
        if isinstance(node, dict) and node.get("@") == "ref":
            ref = node.get("id")
            if not isinstance(ref, int) or isinstance(ref, bool) or ref not in self._objects:
                raise Damaged(where, f"refers to an object not read before ({ref!r})")
            value = self._objects[ref]
            if not spec.holds(value):
                raise Damaged(where, f"refers to a {type(value).__name__}, not what it holds")
            return value
        return spec.read(self, node, where)

    def scalar(self, node: dict, where: str) -> Any:
        """A NumPy scalar node (``{"@": "scalar", "dtype": …, "v": …}``)."""
        dtype = node.get("dtype")
        if dtype not in _SCALARS:
            raise Damaged(where, f"a scalar of dtype {dtype!r}")
        value = PLAIN.read(self, node.get("v"), where)
        if isinstance(value, str | list) or value is None:
            raise Damaged(where, f"a scalar of value {value!r}")
        try:
            return np.dtype(dtype).type(value)
        except (OverflowError, ValueError, TypeError):
            raise Damaged(where, f"{value!r} does not fit a {dtype}") from None

    def new(self, node: dict, where: str, what: Any = None) -> Any:
        """A new object from ``node``: an array, a container of ``what`` items, a bit
        generator or generator, or an instance of one of the classes ``what``."""
        tag = node["@"]
        if tag in ("array", "rows"):
            return self._keep(node, self._array(node, tag, where))
        if tag in _CONTAINERS or tag == "dict":
            return self._container(node, tag, where, what)
        if tag == "bitgen":
            return self._keep(node, self._bitgen(node, where))
        if tag == "generator":
            bitgen = self.read(node.get("bitgen"), BitGen(), where)
            return self._keep(node, np.random.Generator(bitgen))
        return self._instance(node, where, what)

    def _keep(self, node: dict, obj: Any) -> Any:
        ref = node.get("id")
        if not isinstance(ref, int) or isinstance(ref, bool) or ref in self._objects:
            raise Damaged("id", f"{ref!r} is not a new object's id")
        self._objects[ref] = obj
        return obj

    def _container(self, node: dict, tag: str, where: str, what: Any) -> Any:
        items = node["v"]
        if tag == "dict":
            key, value = what
            if not all(isinstance(p, list) and len(p) == 2 for p in items):
                raise Damaged(where, "a mapping whose items are not pairs")
            out: dict = self._keep(node, {})  # registered before its items, like every mutable
            for k, x in items:
                name = self.read(k, key, where)
                out[name] = self.read(x, value, f"{where}.{name}")
            return out
        if tag in ("tuple", "frozenset"):  # immutable: built from its items, then registered
            read = [self.read(x, what, f"{where}[{i}]") for i, x in enumerate(items)]
            return self._keep(node, _CONTAINERS[tag](read))
        if tag == "deque":
            maxlen = node.get("maxlen")
            if maxlen is not None and (not isinstance(maxlen, int) or not 0 <= maxlen <= 2**31):
                raise Damaged(where, f"a deque of maxlen {maxlen!r}")
            out = self._keep(node, deque(maxlen=maxlen))
        else:
            out = self._keep(node, _CONTAINERS[tag]())
        add = out.add if tag == "set" else out.append
        for i, x in enumerate(items):
            add(self.read(x, what, f"{where}[{i}]"))
        return out

    def _array(self, node: dict, tag: str, where: str) -> np.ndarray:
        data = self._stored(node.get("k"), where)
        if tag == "array":
            return np.ascontiguousarray(data)
        shape, dtype = node.get("shape"), node.get("dtype")
        ok = isinstance(shape, list) and len(shape) == 2 and dtype in _SCALARS
        ok = ok and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in shape)
        if not ok or array_bytes(tuple(shape), np.dtype(dtype)) > MAX_ARRAY_BYTES:
            raise Damaged(where, f"a table of shape {shape!r} and dtype {dtype!r}")
        rows = self._stored(f"{node['k']}_rows", where)
        if rows.dtype != np.int64 or rows.ndim != 1 or data.shape != (len(rows), shape[1]):
            raise Damaged(where, f"a table's rows of shape {data.shape}, not ({len(rows)}, …)")
        if data.dtype.str != dtype or (len(rows) and not 0 <= rows.min() <= rows.max() < shape[0]):
            raise Damaged(where, f"a table's rows outside its {shape[0]} rows, or not {dtype}")
        out = np.zeros(shape, dtype=np.dtype(dtype))
        out[rows] = data
        return out

    def _stored(self, key: Any, where: str) -> np.ndarray:
        if not isinstance(key, str) or key not in self.arrays:
            raise Damaged(where, f"names an array the file lacks ({key!r})")
        data = self.arrays[key]
        if data.dtype.str not in _SCALARS:
            raise Damaged(where, f"an array of dtype {data.dtype.str!r}")
        return data

    def _bitgen(self, node: dict, where: str) -> np.random.BitGenerator:
        cls = BITGENS.get(node.get("cls"))  # type: ignore[arg-type]
        if cls is None:
            raise Damaged(where, f"a bit generator of kind {node.get('cls')!r}")
        state = self.read(node.get("state"), Map(Str(64), _BitState()), where)
        gen = cls()
        try:
            gen.state = state
        except (ValueError, TypeError, KeyError, OverflowError) as err:
            raise Damaged(where, f"a bit generator's state is wrong ({err})") from None
        return gen

    def _instance(self, node: dict, where: str, classes: tuple[type, ...]) -> Any:
        name = node.get("cls")
        saved = self._classes.get(name) if isinstance(name, str) else None
        if saved is None or saved.cls not in classes:
            allowed = ", ".join(c.__name__ for c in classes)
            raise Damaged(where, f"class {name!r} is not one it may hold ({allowed})")
        return saved.decode(self, node, where)


class _BitState(Spec):
    """A bit generator's state: integers of up to 128 bits, names, and nested states."""

    def read(self, dec: Decoder, node: Any, where: str) -> Any:
        if isinstance(node, dict) and node.get("@") == "dict":
            return Map(Str(64), _BitState()).read(dec, node, where)
        if isinstance(node, str) and len(node) <= 64:
            return node
        if isinstance(node, int) and not isinstance(node, bool) and 0 <= node < 2**128:
            return node
        raise Damaged(where, f"a bit generator's state holds {node!r}")

    def holds(self, value: Any) -> bool:
        return False
