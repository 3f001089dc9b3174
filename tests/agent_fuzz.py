"""The agent-file fuzzer's mutations and its worker (``test_agent_file_fuzz`` runs it).

Every mutation edits one array (values, shape, dtype) or one node of the JSON header (a value,
a class name, an id, a reference) of a saved agent, or one byte of the file. The worker loads
each mutated file and, if it loads, runs it on for a few hundred steps; it prints one line per
mutation (``index outcome``) as soon as it is done, so the parent can tell which one a signal
or a hang came from.

    python tests/agent_fuzz.py DIR START STRIDE   # mutations START, START + STRIDE, … of DIR
"""

from __future__ import annotations

import io
import json
import sys
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

KINDS = ("primitive", "doorway", "acquire", "acquire-paper", "scripted")
HEADER_SAMPLE = 30
"""Header nodes edited per kind (drawn with a fixed seed: the same every run)."""
BYTE_SAMPLE = 12
EVIL_CLASSES = (
    "acquire_pymunk.experiments.executors:multiprocessing.heap.tempfile._TemporaryFileCloser",
    "acquire_pymunk.experiments.executors:threading.Thread",
    "acquire_pymunk.saving:io.FileIO",
    "os:system",
    "builtins:eval",
    "acquire_pymunk.learning.options:MacroBank",
    "MacroBank",
    "PrimitiveQAgent",
    "AcquireMacrosAgent",
    "State",
)

Edit = Callable[[np.ndarray], np.ndarray | None]


def _numeric(f: Callable[[np.ndarray], np.ndarray]) -> Edit:
    return lambda a: f(a) if a.dtype.kind in "iuf" and a.size else None


def _cast(values: np.ndarray, dtype: np.dtype) -> np.ndarray:
    """``values`` as ``dtype``, integers clipped to its range."""
    if dtype.kind in "iu":
        info = np.iinfo(dtype)
        return np.clip(values, float(info.min), float(info.max) / 2).astype(dtype)
    return values.astype(dtype)


ARRAY_EDITS: dict[str, Edit] = {
    "plus1000": _numeric(lambda a: _cast(a.astype(np.float64) + 1000, a.dtype)),
    "minus1": _numeric(
        lambda a: _cast(np.full(a.shape, -1.0 if a.dtype.kind != "u" else 2e18), a.dtype)
    ),
    "huge": _numeric(
        lambda a: _cast(np.full(a.shape, 1e308 if a.dtype.kind == "f" else 2e18), a.dtype)
    ),
    "first+1000": _numeric(lambda a: _first(a, 1000)),
    "nan": lambda a: _first(a, np.nan) if a.dtype.kind == "f" and a.size else None,
    "two": lambda a: np.full_like(a, 2) if a.dtype in (bool, np.uint8) and a.size else None,
    "shorter": lambda a: a[:-1] if len(a) else a[None],
    "other_dtype": lambda a: a.astype(np.float32 if a.dtype != np.float32 else np.int64),
}


def _first(a: np.ndarray, v: float) -> np.ndarray:
    out = a.astype(np.float64)
    flat = out.reshape(-1)
    flat[0] = (flat[0] + v) if v == v else v
    return _cast(out, a.dtype)


def _nodes(node, path=()) -> Iterator[tuple[tuple, object]]:
    yield path, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _nodes(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _nodes(v, (*path, i))


def _set(header: dict, path: tuple, value) -> dict:
    out = json.loads(json.dumps(header))
    target = out
    for p in path[:-1]:
        target = target[p]
    if value is _DROP:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return out


_DROP = object()


def _header_values(path: tuple, node) -> list:
    """Edits of one header node."""
    key = path[-1] if path else None
    if key == "cls":
        return list(EVIL_CLASSES)
    if isinstance(node, bool):
        return [not node, 2, None]
    if isinstance(node, int):
        return [node + 1000, -1 - node, 10**400, "x"]
    if isinstance(node, float):
        return [1e308, -node - 1.0, "nan", None]
    if isinstance(node, str):
        return ["", "x" * 5000, "a\nb", 3]
    if isinstance(node, list):
        return [node[:-1], [*node, node[0]] if node else [None], {}]
    if isinstance(node, dict):
        return [_DROP, {"@": "ref", "id": 0}, {"@": "ref", "id": 10**6}, []]
    return [1]


def mutations(path: Path) -> Iterator[tuple[str, Callable[[], bytes]]]:
    """Every mutation of the saved agent at ``path``: its label, and how to make the file's
    bytes (made only by the worker that tries it)."""
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    members = {k: _member(a) for k, a in arrays.items()}
    header = json.loads(bytes(arrays["__header__"]).decode())
    for k in sorted(arrays, key=lambda k: (len(k), k)):
        if k == "__header__":
            continue
        for name, edit in ARRAY_EDITS.items():
            new = edit(arrays[k])
            if new is not None:
                yield f"{path.stem}:{k}:{name}", lambda k=k, new=new: _npz({k: new}, members)
    nodes = list(_nodes(header))
    rng = np.random.default_rng(20261223)
    chosen = [nodes[i] for i in rng.choice(len(nodes), min(HEADER_SAMPLE, len(nodes)), False)]
    chosen += [(p, n) for p, n in nodes if p and p[-1] in ("cls", "class", "format")]
    for p, node in chosen:
        for value in _header_values(p, node):
            if value is _DROP and not p:
                continue
            where = "/".join(map(str, p))
            try:
                edited = _set(header, p, value) if p else value
            except (KeyError, IndexError, TypeError):
                continue
            blob = np.frombuffer(json.dumps(edited).encode(), dtype=np.uint8)
            yield (
                f"{path.stem}:header/{where}={str(value)[:20]!r}",
                lambda blob=blob: _npz({"__header__": blob}, members),
            )
    good = path.read_bytes()
    for i in np.random.default_rng(7).integers(0, len(good), BYTE_SAMPLE):
        bad = bytearray(good)
        bad[i] ^= 0xFF
        yield f"{path.stem}:byte{int(i)}", lambda bad=bytes(bad): bad


def _member(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, a, allow_pickle=False)
    return buf.getvalue()


def _npz(changed: dict[str, np.ndarray], members: dict[str, bytes]) -> bytes:
    """An uncompressed ``.npz`` of ``members`` (stored arrays), ``changed`` ones replaced."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as zf:
        for k, data in members.items():
            zf.writestr(f"{k}.npy", _member(changed[k]) if k in changed else data)
    return buf.getvalue()


def all_mutations(folder: Path) -> Iterator[tuple[str, Callable[[], bytes]]]:
    for kind in KINDS:
        yield from mutations(folder / f"{kind}.npz")


def _small(spec):
    """``spec`` with every tiling's memory at most 1,024 (hashed where its codes do not fit):
    the same code paths as the paper's tilings, in files a hundred times smaller."""
    import dataclasses

    tilings = tuple(dataclasses.replace(t, memory=min(t.memory, 1024)) for t in spec.tilings)
    return dataclasses.replace(spec, tilings=tilings)


def build_agents(folder: Path) -> None:
    """Train one agent of each of :data:`KINDS` and save it in ``folder`` (what is mutated)."""
    import dataclasses

    import acquire_pymunk as ap
    from acquire_pymunk.experiments.registry import AGENT_KINDS
    from acquire_pymunk.learning.features import macro_features, main_features

    folder.mkdir(parents=True, exist_ok=True)
    for kind in KINDS:
        env = ap.ForagingEnv("two_rooms", backend="analytic")
        spec = AGENT_KINDS[kind]
        if spec.agent == "scripted":
            agent = spec.build(env)
        else:
            cfg = dataclasses.replace(spec.learning, macro_replay_memory=64)
            sc, names = env.scenario, env.observation_names
            features = {
                "features": _small(main_features(cfg.main_features, sc.sensors, sc.n_rooms)),
                "macro_features_spec": _small(macro_features(sc.sensors, sc.n_rooms,
                                                             kind=cfg.macro_features)),
            }  # fmt: skip
            cls = {"primitive": ap.PrimitiveQAgent, "doorway": ap.DoorwayMacroAgent}.get(spec.agent)
            if cls is ap.PrimitiveQAgent:
                del features["macro_features_spec"]
            if cls is None:
                discovery = dataclasses.replace(spec.discovery, max_macros=4)
                agent = ap.AcquireMacrosAgent(sc, names, env.action_space.n, cfg, discovery,
                                              **features)  # fmt: skip
            else:
                agent = cls(sc, names, env.action_space.n, cfg, **features)
        ap.run_agent(env, agent, 60_000, 0)
        ap.save_agent(agent, folder / f"{kind}.npz")


def _outcome(data: bytes, scratch: Path, env) -> str:
    """``refused`` (one line), ``ran``, or what went wrong."""
    import acquire_pymunk as ap
    from acquire_pymunk.errors import ConfigError

    target = scratch / "mutated.npz"
    target.write_bytes(data)
    try:
        agent = ap.load_agent(target)
    except ConfigError as err:
        return "refused" if "\n" not in str(err) else f"MULTILINE {err!r}"
    except BaseException as err:
        return f"RAISED {type(err).__name__}: {err}"[:300]
    try:
        env.reset(seed=0)
        ap.run_agent(env, agent, 300, resume=True)
    except ConfigError as err:
        return "refused-late" if "\n" not in str(err) else f"MULTILINE {err!r}"
    except BaseException as err:
        return f"RUN RAISED {type(err).__name__}: {err}"[:300]
    return "ran"


def main(folder: str, start: str, stride: str = "1") -> None:
    """Try mutations ``start``, ``start + stride``, … of ``folder``'s agents, one line each:
    ``begin i`` before it is tried, ``i<TAB>label<TAB>outcome`` after."""
    import acquire_pymunk as ap

    folder_path, first, step = Path(folder), int(start), int(stride)
    scratch = folder_path / f"scratch-{first % step}"
    scratch.mkdir(exist_ok=True)
    env = ap.ForagingEnv("two_rooms", backend="analytic")
    for i, (label, make) in enumerate(all_mutations(folder_path)):
        if i < first or (i - first) % step:
            continue
        print("begin", i, flush=True)
        print(i, label, _outcome(make(), scratch, env).replace("\n", " "), sep="\t", flush=True)
    print("done", flush=True)


if __name__ == "__main__":
    main(*sys.argv[1:4])
