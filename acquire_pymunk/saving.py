"""Trained agents and environments as files: ``save_agent``/``load_agent``, ``save_env``/``load_env``.

A file is a NumPy ``.npz`` (no pickle, read with ``allow_pickle=False``): the agent's arrays, and a
JSON header (``__header__``) holding the file's format (:data:`AGENT_FORMAT`: a version reads
its own format only), the package version that wrote it, the agent's class and the graph of its
Python state, in which every object is of a class of this package (anything else is refused on
save and on load). Arrays shared between objects stay shared; the value tables keep only the rows
the agent has touched. A saved agent continues exactly where it stopped: a run of 2N steps, and a
run of N steps saved, loaded and continued for N (``run_agent(..., resume=True)``), give the same
rewards, macros and weights (a test checks every agent kind on both backends).

>>> import acquire_pymunk as ap, tempfile, pathlib
>>> env = ap.ForagingEnv("two_rooms", backend="analytic")
>>> agent = ap.PrimitiveQAgent(env.scenario, env.observation_names, 13)
>>> _ = ap.run_agent(env, agent, 500, seed=0)
>>> path = pathlib.Path(tempfile.mkdtemp()) / "agent.npz"
>>> ap.save_agent(agent, path) == path, type(ap.load_agent(path)).__name__
(True, 'PrimitiveQAgent')
"""

from __future__ import annotations

import enum
import importlib
import io
import json
import tomllib
import zipfile
import zlib
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np

from acquire_pymunk._version import package_version
from acquire_pymunk.errors import ConfigError

__all__ = [
    "AGENT_FORMAT",
    "ENV_FORMAT",
    "agent_bytes",
    "agent_header",
    "load_agent",
    "load_env",
    "save_agent",
    "save_env",
]

AGENT_FORMAT = "acquire_pymunk agent 4"
ENV_FORMAT = "acquire_pymunk env 2"
_HEADER = "__header__"
_BITGENS = {c.__name__: c for c in (np.random.PCG64, np.random.PCG64DXSM, np.random.SFC64,
                                    np.random.Philox)}  # fmt: skip


class _Encoder:
    """An object graph to JSON plus arrays, keeping shared objects shared."""

    def __init__(self, row_tables: dict[int, np.ndarray] | None = None) -> None:
        self.arrays: dict[str, np.ndarray] = {}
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
            return self._array(v)
        if isinstance(v, list | tuple | set | frozenset | deque) and not hasattr(v, "_fields"):
            items = [self.encode(x, f"{where}[{i}]") for i, x in enumerate(v)]
            kind = type(v).__name__
            return {"@": kind, "v": items, **({"maxlen": v.maxlen} if kind == "deque" else {})}
        if type(v) is dict:
            pairs = [[self.encode(k, where), self.encode(x, f"{where}.{k}")] for k, x in v.items()]
            return {"@": "dict", "v": pairs}
        if isinstance(v, np.random.BitGenerator) and type(v).__name__ in _BITGENS:
            return {"@": "bitgen", "cls": type(v).__name__, "state": self.encode(v.state, where)}
        if isinstance(v, np.random.Generator):
            return {"@": "generator", "bitgen": self.encode(v.bit_generator, where)}
        return self._object(v, where)

    def _array(self, a: np.ndarray) -> dict:
        if a.dtype.hasobject:
            raise ConfigError("agent", "an object array", "cannot be saved")
        key = f"a{len(self.arrays)}"
        rows = self._rows.get(id(a))
        if rows is not None:  # a value table: only the rows in use
            self.arrays[key] = np.ascontiguousarray(a[rows])
            self.arrays[key + "_rows"] = rows
            return {"@": "rows", "k": key, "shape": list(a.shape), "dtype": a.dtype.str}
        self.arrays[key] = np.ascontiguousarray(a)
        return {"@": "array", "k": key}

    def _object(self, v: Any, where: str) -> dict:
        cls = type(v)
        if not cls.__module__.startswith("acquire_pymunk.") or "<locals>" in cls.__qualname__:
            raise ConfigError(
                where, cls.__qualname__, "is not a class of acquire_pymunk; cannot save it"
            )
        if isinstance(v, enum.Enum):
            return {"@": "enum", "cls": _path(cls), "v": v.value}
        if hasattr(v, "_fields"):  # a NamedTuple record
            items = [self.encode(x, f"{where}.{f}") for f, x in zip(v._fields, v, strict=True)]
            return {"@": "record", "cls": _path(cls), "v": items}
        state = dict(getattr(v, "__dict__", {}))
        for slot in getattr(cls, "__slots__", ()):
            if hasattr(v, slot):
                state[slot] = getattr(v, slot)
        fields = {k: self.encode(x, f"{where}.{k}") for k, x in state.items()}
        return {"@": "object", "cls": _path(cls), "v": fields}


def _path(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def _class(path: str) -> type:
    """A class of this package by ``module:qualname`` (nothing else is ever imported)."""
    module, _, name = path.partition(":")
    if not module.startswith("acquire_pymunk.") or not name or "<" in name:
        raise ValueError(f"class {path!r} is not one of acquire_pymunk's")
    obj: Any = importlib.import_module(module)
    for part in name.split("."):
        obj = getattr(obj, part)
    if not isinstance(obj, type):
        raise ValueError(f"{path!r} is not a class")
    return obj


class _Decoder:
    def __init__(self, arrays: Any) -> None:
        self.arrays = arrays
        self._objects: dict[int, Any] = {}

    def decode(self, v: Any) -> Any:
        if not isinstance(v, dict):
            return v
        tag = v["@"]
        if tag == "float":
            return float(v["v"])
        if tag == "scalar":
            return np.dtype(v["dtype"]).type(self.decode(v["v"]))
        if tag == "ref":
            return self._objects[v["id"]]
        return self._new(v, tag)

    def _keep(self, v: dict, obj: Any) -> Any:
        self._objects[v["id"]] = obj
        return obj

    def _new(self, v: dict, tag: str) -> Any:
        if tag in ("array", "rows"):
            return self._keep(v, self._array(v, tag))
        if tag in ("list", "set", "deque", "dict"):  # mutable: registered before their items
            empty: Any = {"list": list, "set": set, "dict": dict}.get(tag)
            out = self._keep(v, empty() if empty else deque(maxlen=v["maxlen"]))
            if tag == "dict":
                out.update((self.decode(k), self.decode(x)) for k, x in v["v"])
            elif tag == "set":
                out.update(self.decode(x) for x in v["v"])
            else:
                out.extend(self.decode(x) for x in v["v"])
            return out
        if tag in ("tuple", "frozenset"):
            items = [self.decode(x) for x in v["v"]]
            return self._keep(v, tuple(items) if tag == "tuple" else frozenset(items))
        if tag == "bitgen":
            gen = _BITGENS[v["cls"]]()
            gen.state = self.decode(v["state"])
            return self._keep(v, gen)
        if tag == "generator":
            return self._keep(v, np.random.Generator(self.decode(v["bitgen"])))
        cls = _class(v["cls"])
        if tag == "enum":
            return self._keep(v, cls(v["v"]))
        if tag == "record":
            return self._keep(v, cls(*[self.decode(x) for x in v["v"]]))
        obj = self._keep(v, cls.__new__(cls))
        for k, x in v["v"].items():
            object.__setattr__(obj, k, self.decode(x))
        return obj

    def _array(self, v: dict, tag: str) -> np.ndarray:
        data = self.arrays[v["k"]]
        if tag == "array":
            return data.copy()
        out = np.zeros(v["shape"], dtype=np.dtype(v["dtype"]))
        out[self.arrays[v["k"] + "_rows"]] = data
        return out


def save_agent(agent: Any, path: str | Path, meta: dict | None = None) -> Path:
    """Write ``agent`` (any kind of this package's, at any point of a run) to ``path`` (``.npz``),
    with ``meta`` (JSON values: what the file is, e.g. its experiment run) in its header.

    Raises:
        ConfigError: for an agent holding an object of a class outside this package.
    """
    path = Path(path)
    _write_atomic(path, agent_bytes(agent, meta))
    return path


def agent_bytes(agent: Any, meta: dict | None = None) -> bytes:
    """The bytes of :func:`save_agent`'s file."""
    enc = _Encoder(_value_tables(agent))
    root = enc.encode(agent, "agent")
    header = {"format": AGENT_FORMAT, "package": package_version(),
              "class": _path(type(agent)), "meta": meta or {}, "root": root}  # fmt: skip
    return _npz(header, enc.arrays)


def agent_header(path: str | Path) -> dict:
    """The header of an agent file (its version, class and ``meta``), without reading the
    arrays: how a folder checks its agent files quickly.

    Raises:
        ConfigError: as :func:`load_agent`.
    """
    return _read(path, AGENT_FORMAT, arrays=False)[0]


def _value_tables(agent: Any) -> dict[int, np.ndarray]:
    """The main value table's touched rows (most rows of the paper's tilings are never used)."""
    q = getattr(agent, "q", None)
    if q is None or not hasattr(q, "touched"):
        return {}
    return {id(q._w): np.flatnonzero(q.touched)}


def load_agent(path: str | Path) -> Any:
    """The agent saved in ``path``, ready to continue (``run_agent(..., resume=True)``).

    Raises:
        ConfigError: for a file that is not an agent file of this version, or is damaged.
    """
    header, arrays = _read(path, AGENT_FORMAT)
    try:
        return _Decoder(arrays).decode(header["root"])
    except (KeyError, ValueError, TypeError, AttributeError, ImportError) as err:
        raise ConfigError("agent file", str(path), f"is damaged ({err})") from None


def save_env(env: Any, path: str | Path) -> Path:
    """Write a :class:`~acquire_pymunk.ForagingEnv`'s state (world, robot, food, random streams)."""
    from acquire_pymunk.scenario import scenario_to_toml

    task, enc = env.task, _Encoder()
    header = {
        "format": ENV_FORMAT, "package": package_version(), "backend": env.backend.value,
        "scenario": scenario_to_toml(env.scenario),
        "np_random": enc.encode(env.np_random, "np_random"),
        "task_stream": task._generator is env.np_random,
    }  # fmt: skip
    w = task.world
    arrays = {"state": env.sim.state_array, "ints": w.ints, "floats": w.floats, "obs": w.obs,
              "raw": w.raw, "rs": w.rs}  # fmt: skip
    return _write(path, header, arrays)


def load_env(path: str | Path) -> Any:
    """The environment saved in ``path``, in the state it was saved in."""
    from acquire_pymunk import _world as W
    from acquire_pymunk.dynamics import RobotState
    from acquire_pymunk.env import ForagingEnv
    from acquire_pymunk.learning.rng import RandomStream
    from acquire_pymunk.scenario import scenario_from_dict

    header, arrays = _read(path, ENV_FORMAT)
    try:
        scenario = scenario_from_dict(tomllib.loads(header["scenario"]), source=str(path))
        env = ForagingEnv(scenario, backend=header["backend"])
        env.reset(seed=0)
        env.np_random = _Decoder(arrays).decode(header["np_random"])
        env.sim.reset(RobotState(*arrays["state"].tolist()))
        task = env.task
        if header["task_stream"]:
            task._generator, task._stream = env.np_random, RandomStream(env.np_random.bit_generator)
            task.world = task._build()
        w = task.world
        w.ints[W.W_ROOM :] = arrays["ints"][W.W_ROOM :]
        for name in ("floats", "obs", "raw", "rs"):
            getattr(w, name)[:] = arrays[name]
    except (KeyError, ValueError, TypeError, tomllib.TOMLDecodeError) as err:
        raise ConfigError("env file", str(path), f"is damaged ({err})") from None
    return env


def _write(path: str | Path, header: dict, arrays: dict[str, np.ndarray]) -> Path:
    path = Path(path)
    _write_atomic(path, _npz(header, arrays))
    return path


def _write_atomic(path: Path, data: bytes) -> None:
    from acquire_pymunk.experiments.results import write_bytes_atomic

    write_bytes_atomic(path, data, fsync=True)


def _npz(header: dict, arrays: dict[str, np.ndarray]) -> bytes:
    buf = io.BytesIO()
    blob = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    np.savez_compressed(buf, **{_HEADER: blob}, **arrays)
    return buf.getvalue()


def _read(path: str | Path, kind: str, arrays: bool = True) -> tuple[dict, Any]:
    """The header and arrays of a file of ``kind``, or a one-line ConfigError."""
    what = kind.split()[1] + " file"
    try:
        with np.load(path, allow_pickle=False) as npz:
            header = json.loads(bytes(npz[_HEADER]).decode())
            data = {k: npz[k] for k in npz.files} if arrays else {}
    except FileNotFoundError:
        raise ConfigError(what, str(path), "does not exist") from None
    except (zipfile.BadZipFile, zlib.error) as err:
        raise ConfigError(what, str(path), f"is damaged ({err})") from None
    except (OSError, ValueError, KeyError, EOFError) as err:
        raise ConfigError(what, str(path), f"is not a readable {what} ({err})") from None
    if not isinstance(header, dict) or not str(header.get("format", "")).startswith(kind[:-2]):
        got = header.get("format") if isinstance(header, dict) else None
        raise ConfigError(what, str(path), f"is not an {what} ({got!r})")
    if header["format"] != kind:
        raise ConfigError(
            what, str(path),
            f"was written by acquire_pymunk {header.get('package')} in {header['format']!r}; "
            f"this version ({package_version()}) reads {kind!r}",
        )  # fmt: skip
    return header, data
