"""A run file: one ``.npz`` per finished run (NumPy only, no pickle), written atomically, read back
checked whole (every array against its meta before it is inflated).

Layout of ``DIR/runs/<agent>-<k>.npz``:

=======================  ==========================================================================
``curve``                cumulative reward after every ``curve_stride`` steps, int64 ``(steps//stride,)``
``macro_created_at``     per macro: agent step of creation (0 for given macros), int64
``macro_executions``     times started, int64
``macro_successes``      times it ended in its subgoal, int64
``macro_subgoal_xy``     subgoal centroid in the world, float64 ``(n, 2)``, nan if never visited
``macro_dropped``        dropped by the ``auto`` filter, bool
``macro_histograms``     true positions per 1 ft tile while in the subgoal, int32 ``(n, ny, nx)``
``meta``                 a JSON string: agent, run, seed, steps, curve_stride, total_reward, seconds,
                         macro_names
=======================  ==========================================================================

Which doorways a macro's subgoal is near is not stored: it is derived from ``macro_histograms`` and
the experiment's world (:meth:`RunResult.macro_doorways`), so every reader applies the one rule of
:func:`acquire_pymunk.discovery.inverse.subgoal_doorways`. (Files written before that rule hold a
``macro_near_doorway`` array, which is ignored.)
"""

from __future__ import annotations

import io
import json
import math
import unicodedata
from pathlib import Path

import numpy as np

from acquire_pymunk.experiments.results import RunResult, write_bytes_atomic

__all__ = ["MAX_POSITION", "MAX_RUN_VALUE", "MAX_TILES", "DamagedRun", "load_run", "save_run"]


class DamagedRun(Exception):
    """A run file that cannot be read back whole (truncated, garbage, wrong layout, not a file)."""

    def __init__(self, path: Path, reason: str) -> None:
        self.path = path
        self.reason = reason
        super().__init__(f"{path}: {reason}")

    def __reduce__(self) -> tuple:
        return (type(self), (self.path, self.reason))


_ARRAYS = (
    "curve", "macro_created_at", "macro_executions", "macro_successes", "macro_subgoal_xy",
    "macro_dropped", "macro_histograms",
)  # fmt: skip


_META = {
    "agent": str, "run": int, "seed": int, "steps": int, "curve_stride": int,
    "total_reward": (int, float), "seconds": (int, float), "macro_names": list,
}  # fmt: skip


MAX_RUN_VALUE = 2**53
"""The largest count or time a run file may hold (every integer below it is a float too)."""


MAX_TILES = 1 << 22
"""The most tiles a run file's subgoal histograms may have per macro."""


MAX_POSITION = 1e5
"""Feet: beyond any world (a scenario's coordinates are within ±10,000 ft)."""


def load_run(path: Path, grid: tuple[int, int] | None = None) -> RunResult:
    """Read a run written by :func:`save_run` (no pickle), checking its whole layout; every
    array's shape is checked against its meta before it is inflated (``grid``: the world's
    tiles, ``(ny, nx)``, which its histograms must have).

    Raises:
        DamagedRun: for anything but a complete run file.
    """
    from acquire_pymunk.saving.npz import NpzError, read_npz

    path = Path(path)
    if path.is_symlink() and not path.exists():
        raise DamagedRun(path, "a link to nothing")
    if not path.is_file():
        raise DamagedRun(path, "not a file")
    try:
        meta = _meta(path, read_npz(path, ("meta",), limit=1 << 24)["meta"])
        arrays = read_npz(path, _ARRAYS, _expected_shapes(meta, grid))
    except DamagedRun:
        raise
    except (NpzError, OSError) as err:
        raise DamagedRun(path, f"unreadable ({err})") from None
    _check_shapes(path, arrays, meta)
    fields = {key: meta[key] for key in _META}
    fields["macro_names"] = [str(m) for m in meta["macro_names"]]
    return RunResult(**fields, **arrays)


def _meta(path: Path, blob: np.ndarray) -> dict:
    """A run file's meta (a JSON string), every key of its type and within bounds."""
    try:
        meta = json.loads(str(blob))
    except (ValueError, RecursionError) as err:
        raise DamagedRun(path, f"its meta is not JSON ({err})") from None
    if not isinstance(meta, dict):
        raise DamagedRun(path, "its meta is not a JSON object")
    for key, kind in _META.items():
        value = meta.get(key)
        if not isinstance(value, kind) or isinstance(value, bool):
            raise DamagedRun(path, f"meta.{key} is missing or not a {kind}")
        if isinstance(value, int | float) and not -MAX_RUN_VALUE <= value <= MAX_RUN_VALUE:
            raise DamagedRun(path, f"meta.{key} = {str(value)[:40]} is out of range")
    names = meta["macro_names"]
    bad = [n for n in names if not isinstance(n, str) or len(n) > 300 or _unsafe(n)]
    if bad or len(names) > 100_000:
        raise DamagedRun(path, f"meta.macro_names holds {str(bad[:1])[:60] or 'too many'}")
    return meta


def _unsafe(name: str) -> bool:
    """A macro name that would break a table of the report: a control character or ``|``."""
    return "|" in name or any(unicodedata.category(c) == "Cc" for c in name)


def _expected_shapes(meta: dict, grid: tuple[int, int] | None):
    """The check of each array's shape, from the run's meta, before it is inflated."""
    from acquire_pymunk.saving.npz import NpzError

    n, stride = len(meta["macro_names"]), meta["curve_stride"]
    points = meta["steps"] // stride if stride >= 1 else -1
    shapes = {
        "curve": (points,), "macro_created_at": (n,), "macro_executions": (n,),
        "macro_successes": (n,), "macro_subgoal_xy": (n, 2), "macro_dropped": (n,),
    }  # fmt: skip

    def check(name: str, shape: tuple[int, ...], dtype: np.dtype) -> None:
        want = shapes.get(name)
        if name == "macro_histograms":
            ok = len(shape) == 3 and shape[0] == n and shape[1] * shape[2] <= MAX_TILES
            ok = ok and (grid is None or shape[1:] == grid)
            want = (n, *(grid or ("ny", "nx")))
        else:
            ok = shape == want
        if not ok:
            raise NpzError(f"{name} has shape {shape}, not {want}")

    return check


def _check_shapes(path: Path, arrays: dict[str, np.ndarray], meta: dict) -> None:
    curve, n = arrays["curve"], len(meta["macro_names"])
    stride = meta["curve_stride"]
    if stride < 1 or curve.ndim != 1 or curve.dtype.kind not in "iu":
        raise DamagedRun(path, "its curve is not a 1-D integer array")
    if len(curve) != meta["steps"] // stride:
        raise DamagedRun(path, f"its curve has {len(curve)} points, not steps // curve_stride")
    expected = {
        "macro_created_at": (n,), "macro_executions": (n,), "macro_successes": (n,),
        "macro_subgoal_xy": (n, 2), "macro_dropped": (n,),
    }  # fmt: skip
    for key, shape in expected.items():
        if arrays[key].shape != shape or arrays[key].dtype.kind not in "iufb":
            raise DamagedRun(path, f"{key} has shape {arrays[key].shape}, not {shape}")
    hist = arrays["macro_histograms"]
    if hist.ndim != 3 or len(hist) != n or hist.dtype.kind not in "iu":
        raise DamagedRun(path, f"macro_histograms has shape {hist.shape}, not ({n}, ny, nx)")
    _check_values(path, arrays, meta)


def _check_values(path: Path, arrays: dict[str, np.ndarray], meta: dict) -> None:
    """Values a run can have: a curve that only grows, by at most one food a step, ending at
    the total; finite times and positions; counts that add up. A hand-edited file that breaks
    one is damaged, like a truncated one."""
    curve, steps, stride = arrays["curve"], meta["steps"], meta["curve_stride"]
    total, seconds = meta["total_reward"], meta["seconds"]
    gains = np.diff(curve, prepend=0)
    if len(curve) and (gains.min() < 0 or gains.max() > stride):
        raise DamagedRun(path, "its curve is not a cumulative reward of one food a step at most")
    last = int(curve[-1]) if len(curve) else 0
    if not math.isfinite(total) or not last <= total <= last + steps % stride:
        raise DamagedRun(
            path, f"its total_reward {total} disagrees with its curve (ends at {last})"
        )
    if not (math.isfinite(seconds) and seconds >= 0):
        raise DamagedRun(path, f"its seconds {seconds} is not a finite time")
    xy = arrays["macro_subgoal_xy"]
    if (np.abs(xy) > MAX_POSITION).any():  # NaN (never visited) passes
        raise DamagedRun(path, f"macro_subgoal_xy holds a position beyond ±{MAX_POSITION:g} ft")
    ex, ok, at = arrays["macro_executions"], arrays["macro_successes"], arrays["macro_created_at"]
    if (ex < 0).any() or (ok < 0).any() or (ok > ex).any() or (at < 0).any() or (at > steps).any():
        raise DamagedRun(
            path, "its macro counts do not add up (negative, or more successes than runs)"
        )
    if (ex > steps).any():
        raise DamagedRun(path, f"a macro ran more times than the run's {steps} steps")
    hist = arrays["macro_histograms"]
    if (hist < 0).any() or (hist.sum(axis=(1, 2), dtype=np.int64) > steps).any():
        raise DamagedRun(path, "macro_histograms holds a negative count, or more than its steps")


def save_run(result: RunResult, runs_dir: Path) -> Path:
    """Write ``runs_dir/<agent>-<k>.npz`` atomically (a temporary file, fsync, rename)."""
    runs_dir.mkdir(parents=True, exist_ok=True)
    path = runs_dir / f"{result.name}.npz"
    meta = {key: getattr(result, key) for key in _META}
    buffer = io.BytesIO()
    np.savez(
        buffer, **{key: getattr(result, key) for key in _ARRAYS}, meta=np.array(json.dumps(meta))
    )
    write_bytes_atomic(path, buffer.getvalue(), fsync=True)
    return path
