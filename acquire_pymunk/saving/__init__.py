"""Trained agents and environments as files: ``save_agent``/``load_agent``, ``save_env``/``load_env``.

A file is a NumPy ``.npz`` (no pickle): the agent's arrays, and a JSON header (``__header__``)
holding the file's format (:data:`AGENT_FORMAT`: a version reads its own format only), the
package version that wrote it, the agent's class and the graph of its Python state
(``saving.graph``). A file is data, never code: it may hold only the closed set of classes of
``saving.schema``, named exactly, each field read against its spec; sizes are checked before
anything is inflated (``saving.npz``), and every array against the rest of the agent before any
compiled code sees it (``saving.checks``); what is derived (tile coders, the cluster grid, the
compiled step's binding) is rebuilt, not read. Anything else is a one-line ``ConfigError``.
Arrays shared between objects stay shared; the value tables keep only the rows the agent has
touched. A saved agent continues exactly where it stopped: a run of 2N steps, and a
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

import io
import json
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from acquire_pymunk._version import package_version
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.saving.graph import Decoder, Encoder, class_name
from acquire_pymunk.saving.npz import NpzError, read_npz
from acquire_pymunk.saving.specs import GENERATOR, Damaged, Obj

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

AGENT_FORMAT = "acquire_pymunk agent 7"
ENV_FORMAT = "acquire_pymunk env 3"
_HEADER = "__header__"
MAX_HEADER_BYTES = 1 << 28
"""The longest JSON header a file may have (256 MiB)."""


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
    enc = Encoder(_value_tables(agent))
    root = enc.encode(agent, "agent")
    header = {"format": AGENT_FORMAT, "package": package_version(),
              "class": class_name(type(agent)), "meta": meta or {}, "root": root}  # fmt: skip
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
    from acquire_pymunk.saving.schema import saved_classes

    header, arrays = _read(path, AGENT_FORMAT)
    root, cls = header.get("root"), header.get("class")
    saved = saved_classes().get(cls) if isinstance(cls, str) else None
    if saved is None or not isinstance(root, dict) or root.get("cls") != cls:
        raise ConfigError("agent file", str(path), f"is damaged (class {cls!r} is not an agent's, "
                          "or not the one its root holds)")  # fmt: skip
    try:
        return Decoder(arrays).read(root, Obj((saved.cls,)), "agent")
    except Damaged as err:
        raise ConfigError("agent file", str(path), f"is damaged ({err})") from None
    except RecursionError:
        raise ConfigError("agent file", str(path), "is damaged (nested too deep)") from None
    except Exception as err:  # a file is data: whatever it holds, the answer is one line
        raise ConfigError(
            "agent file", str(path), f"is damaged ({type(err).__name__}: {err})"
        ) from None


def save_env(env: Any, path: str | Path) -> Path:
    """Write a :class:`~acquire_pymunk.ForagingEnv`'s state (world, robot, food, random streams)."""
    from acquire_pymunk.scenario import scenario_to_toml

    task, enc = env.task, Encoder()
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
    from acquire_pymunk.dynamics import RobotState
    from acquire_pymunk.env import ForagingEnv
    from acquire_pymunk.learning.rng import RandomStream
    from acquire_pymunk.scenario import scenario_from_dict

    header, arrays = _read(path, ENV_FORMAT)
    try:
        scenario = scenario_from_dict(tomllib.loads(header["scenario"]), source=str(path))
        env = ForagingEnv(scenario, backend=header["backend"])
        env.reset(seed=0)
        env.np_random = Decoder(arrays).read(header["np_random"], GENERATOR, "np_random")
        env.sim.reset(RobotState(*arrays["state"].tolist()))
        task = env.task
        if header["task_stream"]:
            task._generator, task._stream = env.np_random, RandomStream(env.np_random.bit_generator)
            task.world = task._build()
        _restore_world(task.world, arrays, len(scenario.rooms))
    except (KeyError, ValueError, TypeError, IndexError, tomllib.TOMLDecodeError) as err:
        raise ConfigError("env file", str(path), f"is damaged ({err})") from None
    return env


_WORLD_STATE = (
    "W_ROOM",
    "W_FOOD_ROOM",
    "W_LIT",
    "W_COLLIDED",
    "W_ATE",
    "W_CAME_FROM",
    "W_STEP",
    "W_PHASE",
    "W_PHASE_END",
    "W_SHIFTED",
)
"""The world's integers that change as it runs (the rest are its scenario's, rebuilt)."""


def _restore_world(w: Any, arrays: dict, n_rooms: int) -> None:
    """A saved world's state into ``w`` (built from its scenario), checked first: what the
    compiled step indexes with lies within its tables, and the rest is the scenario's."""
    from acquire_pymunk import _world as W
    from acquire_pymunk.learning.rng import BLOCK, MARGIN

    for name in ("ints", "floats", "obs", "raw", "rs"):
        got = arrays[name]
        if got.shape != getattr(w, name).shape or got.dtype != getattr(w, name).dtype:
            raise ValueError(f"its {name} has shape {got.shape} ({got.dtype}), not the world's")
    ints, floats = arrays["ints"], arrays["floats"]
    keep = [getattr(W, k) for k in _WORLD_STATE]
    other = [i for i in range(W.N_WORLD_INT) if i not in keep]
    moving = [W.V_FOOD_X, W.V_FOOD_Y]
    fixed = [i for i in range(W.N_WORLD_FLOAT) if i not in moving]
    if not (np.array_equal(ints[other], w.ints[other]) and
            np.array_equal(floats[fixed], w.floats[fixed])):  # fmt: skip
        raise ValueError("its world's constants are not its scenario's")
    room, food, lit, collided, ate, came, step, phase, end, shifted = (int(ints[i]) for i in keep)
    ok = 0 <= room < n_rooms and 0 <= food < n_rooms and -1 <= came < n_rooms
    ok = ok and -1 <= lit < len(w.obs) and collided in (0, 1) and ate in (0, 1)
    ok = ok and _schedule_ok(w.phases, step, phase, end, shifted)
    pos, end = int(arrays["rs"][0]), int(arrays["rs"][1])
    ok = ok and 0 <= pos <= end <= BLOCK + MARGIN and np.isfinite(floats[moving]).all()
    if not (ok and np.isfinite(arrays["obs"]).all()):
        raise ValueError("its world's state is out of range (room, food, sensors or stream)")
    w.ints[keep] = ints[keep]
    w.floats[moving] = floats[moving]
    for name in ("obs", "raw", "rs"):
        getattr(w, name)[:] = arrays[name]


def _schedule_ok(phases: np.ndarray, step: int, phase: int, end: int, shifted: int) -> bool:
    """Whether a saved food schedule's position is one the world can be in."""
    if not len(phases):
        return phase == end == shifted == 0 and step >= 0
    return (
        0 <= phase < len(phases)
        and 0 <= step < end <= step + phases[phase, 0]
        and (shifted in (0, 1))
    )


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
        data = read_npz(path, None if arrays else (_HEADER,), _header_size)
        header = json.loads(bytes(data.pop(_HEADER)).decode())
    except FileNotFoundError:
        raise ConfigError(what, str(path), "does not exist") from None
    except IsADirectoryError:
        raise ConfigError(what, str(path), "is a folder, not a file") from None
    except NpzError as err:
        raise ConfigError(what, str(path), f"is not a readable {what}: {err}") from None
    except (KeyError, UnicodeDecodeError, ValueError, RecursionError) as err:
        raise ConfigError(what, str(path), f"is not a readable {what} ({err})") from None
    got = header.get("format") if isinstance(header, dict) else None
    if not isinstance(got, str) or not got.startswith(kind[:-2]):
        raise ConfigError(what, str(path), f"is not an {what} ({got!r:.60})")
    if got != kind:
        raise ConfigError(
            what, str(path),
            f"was written by acquire_pymunk {str(header.get('package'))[:40]} in {got[:60]!r}; "
            f"this version ({package_version()}) reads {kind!r}",
        )  # fmt: skip
    return header, data


def _header_size(name: str, shape: tuple[int, ...], dtype: np.dtype) -> None:
    if name == _HEADER and (dtype != np.uint8 or len(shape) != 1 or shape[0] > MAX_HEADER_BYTES):
        raise NpzError(f"its header is not up to {MAX_HEADER_BYTES:,} bytes of text")
