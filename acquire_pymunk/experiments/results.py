"""Results that survive: one ``.npz`` per finished run (NumPy only, no pickle), written atomically.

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

Besides the runs, an experiment folder holds ``summary.json``, ``runs.csv`` and ``curves.csv``, all
written by :func:`write_tables` from the runs and the world.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import unicodedata
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from acquire_pymunk.discovery.inverse import subgoal_doorways
from acquire_pymunk.scenario import Scenario

__all__ = [
    "CURVES_COLUMNS",
    "RUNS_COLUMNS",
    "DamagedRun",
    "RunResult",
    "curves_rows",
    "load_run",
    "run_name",
    "runs_rows",
    "save_figure_atomic",
    "save_run",
    "summary_dict",
    "write_bytes_atomic",
    "write_json_atomic",
    "write_tables",
    "write_text_atomic",
]


@dataclass(frozen=True)
class RunResult:
    """Everything one run records."""

    agent: str
    run: int
    seed: int
    steps: int
    curve_stride: int
    curve: np.ndarray
    total_reward: float
    seconds: float
    macro_names: list[str]
    macro_created_at: np.ndarray
    macro_executions: np.ndarray
    macro_successes: np.ndarray
    macro_subgoal_xy: np.ndarray
    macro_dropped: np.ndarray
    macro_histograms: np.ndarray
    agent_file: bytes | None = field(default=None, repr=False, compare=False)
    """The trained agent as a file's bytes (``saving``), when the run was asked to keep it
    (written to ``DIR/agents/``, never into the run file)."""

    @property
    def name(self) -> str:
        """``<agent>-<run>``, the file's stem."""
        return run_name(self.agent, self.run)

    def food_at(self, steps: int) -> float:
        """The cumulative reward after ``steps`` steps (a point of the curve; the first ``n``
        steps of a run are the ``n``-step run of its seed).

        Raises:
            ValueError: for a step count that is not a point of the curve.
        """
        i = steps // self.curve_stride - 1
        if steps % self.curve_stride or not 0 <= i < len(self.curve):
            raise ValueError(f"{steps:,} steps is not a point of {self.name}'s curve")
        return float(self.curve[i])

    def reward_per_10k(self, start_fraction: float = 0.9) -> float:
        """Reward per 10,000 steps from ``start_fraction`` of the run to its end."""
        n = len(self.curve)
        i = min(n - 1, math.floor(start_fraction * n))
        before = self.curve[i - 1] if i > 0 else 0
        steps = (n - i) * self.curve_stride
        return float(self.curve[-1] - before) * 10_000 / steps

    def macro_doorways(self, scenario: Scenario) -> list[tuple[int, ...]]:
        """Per macro, the indices of the doorways of ``scenario`` its subgoal is near."""
        return [subgoal_doorways(scenario, h) for h in self.macro_histograms]

    def doorways_with_subgoal(self, scenario: Scenario) -> int:
        """How many distinct doorways have some macro's subgoal near them."""
        return _distinct(self.macro_doorways(scenario))

    def same_outcome(self, other: RunResult) -> bool:
        """Equal in everything but the wall time."""
        arrays = (
            "curve", "macro_created_at", "macro_executions", "macro_successes",
            "macro_dropped", "macro_histograms",
        )  # fmt: skip
        return (
            (self.agent, self.run, self.seed, self.steps, self.curve_stride, self.total_reward)
            == (
                other.agent,
                other.run,
                other.seed,
                other.steps,
                other.curve_stride,
                other.total_reward,
            )
            and self.macro_names == other.macro_names
            and all(np.array_equal(getattr(self, a), getattr(other, a)) for a in arrays)
            and np.array_equal(self.macro_subgoal_xy, other.macro_subgoal_xy, equal_nan=True)
        )


def _distinct(doorways: list[tuple[int, ...]]) -> int:
    """How many distinct doorways the macros' subgoals are near, together."""
    return len({d for doors in doorways for d in doors})


def run_name(agent: str, run: int) -> str:
    """File stem of a run."""
    return f"{agent}-{run}"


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


def _number(v: float) -> float | None:
    return None if math.isnan(v) else float(v)


def summary_dict(results: list[RunResult], scenario: Scenario) -> dict:
    """The ``summary.json`` document (keys documented in the README)."""
    runs = []
    for r in sorted(results, key=lambda r: (r.agent, r.run)):
        doorways = r.macro_doorways(scenario)
        macros = [
            {
                "name": r.macro_names[i],
                "created_at": int(r.macro_created_at[i]),
                "executions": int(r.macro_executions[i]),
                "successes": int(r.macro_successes[i]),
                "subgoal_x": _number(r.macro_subgoal_xy[i, 0]),
                "subgoal_y": _number(r.macro_subgoal_xy[i, 1]),
                "near_doorway": bool(doorways[i]),
                "doorways": list(doorways[i]),
                "dropped": bool(r.macro_dropped[i]),
            }
            for i in range(len(r.macro_names))
        ]
        runs.append(
            {
                "agent": r.agent,
                "run": r.run,
                "seed": r.seed,
                "steps": r.steps,
                "total_reward": r.total_reward,
                "curve_stride": r.curve_stride,
                "reward_per_10k_last_10pct": r.reward_per_10k(0.9),
                "doorways_with_subgoal": _distinct(doorways),
                "seconds": r.seconds,
                "macros": macros,
            }
        )
    return {"runs": runs}


RUNS_COLUMNS = (
    "agent", "run", "seed", "steps", "total_reward", "reward_per_10k_last_10pct", "macros",
    "macros_near_doorway", "doorways_with_subgoal", "seconds",
)  # fmt: skip
"""Columns of ``runs.csv``: one row per run."""

CURVES_COLUMNS = ("agent", "run", "step", "cumulative_reward")
"""Columns of ``curves.csv``: one row per run and curve point (tidy, long format)."""


def _ordered(results: list[RunResult]) -> list[RunResult]:
    return sorted(results, key=lambda r: (r.agent, r.run))


def runs_rows(results: list[RunResult], scenario: Scenario) -> list[tuple]:
    """The rows of ``runs.csv`` (see :data:`RUNS_COLUMNS`)."""
    rows = []
    for r in _ordered(results):
        doorways = r.macro_doorways(scenario)
        near = sum(bool(d) for d in doorways)
        distinct = _distinct(doorways)
        row = (r.agent, r.run, r.seed, r.steps, r.total_reward, r.reward_per_10k(0.9))
        rows.append((*row, len(r.macro_names), near, distinct, r.seconds))
    return rows


def curves_rows(results: list[RunResult]) -> list[tuple]:
    """The rows of ``curves.csv`` (see :data:`CURVES_COLUMNS`)."""
    rows = []
    for r in _ordered(results):
        steps = np.arange(1, len(r.curve) + 1) * r.curve_stride
        rows += [(r.agent, r.run, int(s), int(c)) for s, c in zip(steps, r.curve, strict=True)]
    return rows


def _csv_text(columns: tuple[str, ...], rows: list[tuple]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    writer.writerows(rows)
    return buffer.getvalue()


def write_tables(out_dir: str | Path, results: list[RunResult], scenario: Scenario) -> None:
    """Write ``summary.json``, ``runs.csv`` and ``curves.csv`` into ``out_dir``, each atomically."""
    out = Path(out_dir)
    write_json_atomic(out / "summary.json", summary_dict(results, scenario))
    write_text_atomic(out / "runs.csv", _csv_text(RUNS_COLUMNS, runs_rows(results, scenario)))
    write_text_atomic(out / "curves.csv", _csv_text(CURVES_COLUMNS, curves_rows(results)))


def write_text_atomic(path: Path, text: str) -> None:
    """Write text through a temporary file and a rename (which replaces a symbolic link at
    ``path`` itself, never the file it points to)."""
    write_bytes_atomic(path, text.encode("utf-8"))


def write_bytes_atomic(path: Path, data: bytes, *, fsync: bool = False) -> None:
    """Write bytes through a new temporary file beside ``path`` (created afresh: never through
    a link planted at its name) and a rename; with ``fsync``, flushed to the disk first."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(tmp, flags, 0o644)
    except FileExistsError:  # left by a killed process of the same pid, or planted
        os.unlink(tmp)
        fd = os.open(tmp, flags, 0o644)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            if fsync:
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def save_figure_atomic(figure: object, path: Path, dpi: int = 110) -> None:
    """A matplotlib figure as a PNG, written atomically (a kill never leaves a partial file)."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi)  # type: ignore[attr-defined]
    write_bytes_atomic(path, buffer.getvalue())


def write_json_atomic(path: Path, data: dict) -> None:
    """Write JSON through a temporary file and a rename."""
    write_text_atomic(path, json.dumps(data, indent=1, allow_nan=False))
