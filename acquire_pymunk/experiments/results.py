"""Results that survive: a finished run's record (:class:`RunResult`; its file is ``runfile``),
the folder's tables of all of them, and the atomic writes every file of a folder goes through.

Which doorways a macro's subgoal is near is not stored: it is derived from ``macro_histograms`` and
the experiment's world (:meth:`RunResult.macro_doorways`), so every reader applies the one rule of
:func:`acquire_pymunk.discovery.inverse.subgoal_doorways`.

Besides the runs, an experiment folder holds ``summary.json``, ``runs.csv`` and ``curves.csv``, all
written by :func:`write_tables` from the runs and the world.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from acquire_pymunk.discovery.inverse import subgoal_doorways
from acquire_pymunk.scenario import Scenario

__all__ = [
    "CURVES_COLUMNS",
    "RUNS_COLUMNS",
    "RunResult",
    "curves_rows",
    "run_name",
    "runs_rows",
    "save_figure_atomic",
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

    def food_between(self, start: int, end: int) -> float:
        """The reward of steps ``start`` (exclusive) to ``end`` (inclusive), both points of the
        curve (or ``start`` 0).

        Raises:
            ValueError: for a step count that is not a point of the curve, or ``end <= start``.
        """
        if not 0 <= start < end:
            raise ValueError(f"the window {start:,}–{end:,} steps is empty")
        return self.food_at(end) - (self.food_at(start) if start else 0.0)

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
