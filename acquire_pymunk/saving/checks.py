"""What a loaded agent may hold: every array's shape and values against the rest of the agent,
checked before any compiled code sees it, and what is derived rebuilt rather than read.

Each function is the ``restore`` of one saved class (``saving.schema``) and raises
:class:`~acquire_pymunk.saving.specs.Damaged` naming the field. The rules are those the compiled
step relies on without checking: indices within their tables (features within the tilings'
memory, actions within the columns, clusters within the centres, observation entries within the
observation), counts that cannot be negative, a random stream that stays inside its buffer,
and finite weights.
"""

from __future__ import annotations

import math
import unicodedata
from typing import Any

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.kernels import records as R
from acquire_pymunk.saving.specs import Damaged

__all__ = [
    "acquire",
    "bank",
    "kmeans",
    "learner",
    "peaks",
    "record",
    "scripted",
    "stream",
    "trajectories",
    "values",
]


def _need(ok: Any, where: str, why: str) -> None:
    if not ok:
        raise Damaged(where, why)


def _shape(a: np.ndarray, shape: tuple[int, ...], where: str) -> None:
    _need(a.shape == shape, where, f"has shape {a.shape}, not {shape}")


def _within(a: Any, low: float, high: float, where: str) -> None:
    """Every value of ``a`` in ``[low, high)`` (so never NaN)."""
    a = np.asarray(a)
    ok = a.size == 0 or bool(np.all((a >= low) & (a < high)))
    _need(ok, where, f"holds values outside [{low}, {high})")


def _finite(a: Any, where: str) -> None:
    _need(bool(np.all(np.isfinite(a))), where, "holds a value that is not finite")


def _text(s: str, where: str) -> None:
    bad = any(unicodedata.category(c) == "Cc" for c in s)
    _need(not bad, where, f"{s[:40]!r} holds control characters")


def _names(names: tuple[str, ...], where: str) -> None:
    _need(names and len(set(names)) == len(names), where, "must be distinct observation entries")
    for n in names:
        _text(n, where)


def values(q: Any, where: str) -> None:
    """``ActionValues``: one touched flag and one initial weight per row and column."""
    rows, cap = q._w.shape
    _shape(q.touched, (rows,), f"{where}.touched")
    _within(q.touched, 0, 2, f"{where}.touched")
    _shape(q.column_init, (cap,), f"{where}.column_init")
    _finite(q.column_init, f"{where}.column_init")
    _need(1 <= q._n <= cap, f"{where}._n", f"{q._n} columns do not fit the table's {cap}")
    _need(math.isfinite(q.initial_value), f"{where}.initial_value", "must be finite")
    _finite(q._w[q.touched.astype(bool)], f"{where}._w")


def record(r: Any, where: str) -> None:
    """``MacroRecord``: a name one line long, and counts that add up."""
    _text(r.name, f"{where}.name")
    _need(len(r._own) == 3, f"{where}._own", "must hold runs, successes and a success rate")
    runs, wins, rate = r._own
    ok = all(isinstance(x, int | np.integer) and x >= 0 for x in (runs, wins)) and wins <= runs
    _need(ok, f"{where}._own", f"runs {runs!r} and successes {wins!r} do not add up")
    _need(isinstance(rate, float | int) and 0.0 <= rate <= 1.0, f"{where}._own", "a bad rate")
    _need((r._bank is None) == (r._slot == -1), f"{where}._slot", "disagrees with its bank")


def bank(b: Any, where: str) -> None:
    """``MacroBank``: weights of one shape, records in their slots, counts that add up (its
    subgoal tables are rebuilt by the agent, which knows the coding: ``learner``)."""
    cap, size, n_p = b._w.shape
    _need((size, n_p) == (b.size, b.n_primitives), f"{where}._w", f"has shape {b._w.shape}")
    _finite(b._w, f"{where}._w")
    n = len(b.subgoals)
    _need(len(b.records) == n <= cap and n <= b._used <= cap, where, "macros do not fit")
    for m, rec in enumerate(b.records):
        _need(rec._bank is b and rec._slot == m, f"{where}.records[{m}]", "is not in its slot")
        _need(rec.name == b.subgoals[m].name, f"{where}.records[{m}]", "names another macro")
    ints, floats = b.stats
    cols = ints.shape[1]
    _need(cols >= max(1, n), f"{where}.stats", f"has {cols} columns for {n} macros")
    _shape(ints, (R.N_MS_INT, cols), f"{where}.stats.ints")
    _shape(floats, (R.N_MS_FLOAT, cols), f"{where}.stats.floats")
    _within(ints, 0, 2**62, f"{where}.stats.ints")
    _need(bool(np.all(ints[R.MS_SUCCESSES] <= ints[R.MS_EXECUTIONS])), where, "wins > runs")
    _within(floats, 0.0, 1.0 + 1e-12, f"{where}.stats.floats")
    b.by_entry, b.subgoal_codes = None, None  # set by ``learner``


def stream(s: Any, where: str) -> None:
    """``RandomStream``: its position inside its buffer of raw outputs."""
    from acquire_pymunk.learning.rng import BLOCK, MARGIN

    _shape(s.raw, (BLOCK + MARGIN,), f"{where}.raw")
    _shape(s.state, (4,), f"{where}.state")
    pos, end, half, value = (int(x) for x in s.state)
    ok = 0 <= pos <= end <= BLOCK + MARGIN and half in (0, 1) and 0 <= value < 2**32
    _need(ok, f"{where}.state", f"{s.state.tolist()} is not a place in its buffer")


def kmeans(km: Any, where: str) -> None:
    """``AdaptiveKMeans``: the centres and counts; its grid is rebuilt from the centres (the
    search answers the same in any order of the grid's lists: the lowest index of the nearest)."""
    from acquire_pymunk.learning.kernels import clusters as K

    cap, dim = km._centres.shape
    _need(dim == km.dim and cap >= 1, f"{where}._centres", f"has shape {km._centres.shape}")
    _need(km.threshold > 0 and math.isfinite(km.threshold), f"{where}.threshold", "must be > 0")
    _need(1 <= len(km.grid_dims) <= K.MAX_GRID_DIMS, f"{where}.grid_dims", "1 to 4 dimensions")
    _within(km.grid_dims, 0, dim, f"{where}.grid_dims")
    _need(km.n <= cap, f"{where}.n", f"{km.n} clusters do not fit {cap}")
    _shape(km._counts, (cap,), f"{where}._counts")
    _within(km._counts, 0, 2**62, f"{where}._counts")
    _finite(km._centres, f"{where}._centres")
    km.rebuild_index()


def peaks(p: Any, where: str) -> None:
    """``PeakDetector``: the last two rewards and the threshold."""
    _need(math.isfinite(p.threshold), f"{where}.threshold", "must be finite")
    _shape(p.history, (3,), f"{where}.history")
    _need(not np.isnan(p.history).any() and p.history[2] == p.threshold, where, "bad history")


def trajectories(t: Any, where: str) -> None:
    """``TrajectoryBuffer``: the trajectory under way fits its buffer (clusters: ``acquire``)."""
    _need(len(t.buffer) >= 1, f"{where}.buffer", "is empty")
    _shape(t.length, (1,), f"{where}.length")
    _within(t.length, 0, len(t.buffer) + 1, f"{where}.length")
    _need(t.finished.maxlen == t.k, f"{where}.finished", f"keeps {t.finished.maxlen}, not k")


def graph(g: Any, where: str) -> None:
    """``ClusterGraph``: its edges' keys sorted, unique, each of two clusters (the smaller first;
    that they are the agent's clusters: ``acquire``)."""
    from acquire_pymunk.discovery.graph import _SHIFT

    k = g.keys
    _need(k.ndim == 1 and bool(np.all(k[1:] > k[:-1])), f"{where}.keys", "are not sorted, unique")
    lo, hi = k // _SHIFT, k % _SHIFT
    _need(bool(np.all((lo >= 0) & (lo < hi))), f"{where}.keys", "are not edges of two clusters")


def scripted(f: Any, where: str) -> None:
    """``ScriptedForager``: its bounds, tour and memory."""
    from acquire_pymunk._world import N_SIDES
    from acquire_pymunk.learning.kernels import steer as S

    n = len(f.names)
    _names(f.names, f"{where}.names")
    _finite(f.params, f"{where}.turn_gain")
    _bounds(f.bounds, n, f"{where}.bounds")
    _need(f.running_macro == -1, f"{where}.running_macro", "runs no macro")
    length = f.tour.shape[1]
    _need(f.tour.shape[0] == 2, f"{where}.tour", "must be (2, length)")
    _within(f.tour[1], 0, N_SIDES, f"{where}.tour")
    sides = int(f.entries[S.S_SIDES])
    _need(sides < 0 or sides + 2 * N_SIDES <= n, f"{where}.names", "lack side sensors")
    _shape(f.memory, (3,), f"{where}.memory")
    pos, escape, turn = (int(x) for x in f.memory)
    ok = 0 <= pos < max(1, length) and 0 <= escape <= S.ESCAPE_TURN + S.ESCAPE_DRIVE
    _need(ok and turn in (-1, 0, 1), f"{where}.memory", f"{f.memory.tolist()}")


def _bounds(b: np.ndarray, n: int, where: str) -> None:
    _shape(b, (2, n), where)
    _need(not np.isnan(b).any() and bool(np.all(b[0] <= b[1])), where, "low > high or NaN")


def learner(a: Any, where: str) -> None:
    """A ``MacroQAgent`` (and its subclasses): every table against the tilings, the columns,
    the macros and the observation; then the compiled step's binding is rebuilt."""
    names, n_p = a.names, a.n_primitives
    _names(names, f"{where}.names")
    for c in ("coder", "macro_coder"):
        _need(getattr(a, c).names == names, f"{where}.{c}", "codes another observation")
    q, b = a.q, a.bank
    _need(q._w.shape[0] == a.coder.size and q.n_active == a.coder.n_active, f"{where}.q",
          f"has {q._w.shape[0]} rows for {a.coder.size} features")  # fmt: skip
    _need(b.size == a.macro_coder.size and b.n_active == a.macro_coder.n_active, f"{where}.bank",
          "is not of the macros' coding")  # fmt: skip
    _need(b.n_primitives == n_p and q._n == n_p + len(b), f"{where}.q._n", "miscounts columns")
    _subgoals(a, where)
    _settings(a, where)
    _state(a, where)
    _workspace(a, where)
    _need(a._frozen in (0, R.MODE_FROZEN), f"{where}._frozen", f"{a._frozen}")
    _within(np.array(a._forced, dtype=np.int64), 0, q._n, f"{where}._forced")
    a._no_acquire = None
    a._flat = a._bound() if a._flat else None


def _subgoals(a: Any, where: str) -> None:
    from acquire_pymunk.learning.subgoals import _check_code

    n_obs = len(a.names)
    for m, sg in enumerate(a.bank.subgoals):
        code = sg.code()
        try:
            _check_code(code)
        except ConfigError as err:
            raise Damaged(f"{where}.bank.subgoals[{m}]", str(err)) from None
        _need(0 <= code.value_index < n_obs and -1 <= code.room_index < n_obs,
              f"{where}.bank.subgoals[{m}]", "reads an entry the observation lacks")  # fmt: skip
    a.bank.rebuild_codes(a._macro_entries())


def _settings(a: Any, where: str) -> None:
    ints, floats = a._settings
    n_obs, base = len(a.names), R.N_CONFIG_FLOAT
    _shape(floats, (base + 2 * n_obs,), f"{where}._settings.floats")
    bounds = floats[base:].reshape(2, n_obs)
    _bounds(bounds, n_obs, f"{where}._settings.bounds")
    try:
        made = R.build_settings(
            a.config,
            a.n_primitives,
            a.coder.n_active,
            a.macro_coder.n_active,
            bounds,
            **a._clustering_settings(),
        )
    except ConfigError as err:  # fmt: skip
        raise Damaged(f"{where}.config", str(err)) from None
    _need(np.array_equal(ints, made.ints), f"{where}._settings.ints", "disagree with its config")
    same = floats[:base] == made.floats[:base]
    same[R.G_EPSILON] = 0.0 <= floats[R.G_EPSILON] <= 1.0
    _need(bool(same.all()), f"{where}._settings.floats", "disagree with its config")


def _state(a: Any, where: str) -> None:
    si, sf = a._state
    _shape(si, (R.N_STATE_INT,), f"{where}._state.ints")
    _shape(sf, (R.N_STATE_FLOAT,), f"{where}._state.floats")
    _finite(sf, f"{where}._state.floats")
    ncol, n_p = a.q._n, a.n_primitives
    n_m, cap = ncol - n_p, max(1, a.bank.capacity)
    clusters = a.kmeans.n if hasattr(a, "kmeans") else 0
    limits = {
        R.I_T: (0, 2**62), R.I_ACTION: (0, n_p), R.I_RUNNING: (-1, n_m),
        R.I_AGE: (0, a.config.macro_timeout + 1), R.I_NCOL: (ncol, ncol + 1),
        R.I_CLUSTER: (-1, clusters), R.I_NCLUSTERS: (0, clusters + 1),  # bound: k-means
        R.I_FORCE: (-1, ncol), R.I_END: (-1, cap), R.I_REACHED: (0, 2), R.I_START: (-1, cap),
        R.I_REPLAY_N: (0, 2**62), R.I_TRACE_HEAD: (0, a.config.trace_length),
        R.I_TRACE_N: (0, a.config.trace_length + 1),
    }  # fmt: skip
    for slot, (low, high) in limits.items():
        _need(low <= si[slot] < high, f"{where}._state.ints[{slot}]", f"{si[slot]} is not in "
              f"[{low}, {high})")  # fmt: skip


def _workspace(a: Any, where: str) -> None:
    w = a._work
    like = a._workspace(**{k: getattr(w, k) for k in R.WORKSPACE_KEPT})
    memory = a.config.macro_replay_memory if a.config.macro_replay else 1
    n_a, traces = a.coder.n_active, a.config.trace_length
    expect = {"phi": (n_a,), "phi_m": (a.macro_coder.n_active,), "macro_phi": (n_a,),
              "replay_idx": (memory, 2, a.macro_coder.n_active),
              "replay_obs": (memory, len(a.names)), "replay_meta": (memory, 2),
              "trace_rows": (traces, n_a + 1), "trace_e": (traces,)}  # fmt: skip
    for k in R.Workspace._fields:
        _shape(getattr(w, k), expect.get(k, getattr(like, k).shape), f"{where}._work.{k}")
    for k in ("phi", "macro_phi", "phi2"):
        _within(getattr(w, k), 0, a.coder.size, f"{where}._work.{k}")
    for k in ("phi_m", "phi2_m", "replay_idx"):
        _within(getattr(w, k), 0, a.macro_coder.size, f"{where}._work.{k}")
    _within(w.replay_meta[:, 0], 0, a.n_primitives, f"{where}._work.replay_meta")
    _within(w.trace_rows[:, :n_a], -1, a.coder.size, f"{where}._work.trace_rows")
    _within(w.trace_rows[:, n_a], 0, a.n_primitives, f"{where}._work.trace_rows")
    _need(bool(np.all((w.trace_e >= 0.0) & (w.trace_e <= 1.0))), f"{where}._work.trace_e",
          "holds a trace outside [0, 1]")  # fmt: skip
    clusters = a.kmeans.n if hasattr(a, "kmeans") else 0
    _within(w.replay_meta[:, 1], -1, max(clusters, 1), f"{where}._work.replay_meta")
    low, high = R.observation_bounds(a._settings)
    seen = w.replay_obs[: min(int(a._state.ints[R.I_REPLAY_N]), memory)]
    _need(bool(np.all((low <= seen) & (seen <= high))), f"{where}._work.replay_obs",
          "holds an observation outside the bounds")  # fmt: skip
    for k in ("q2", "qm2", "choice", "replay_q"):
        _finite(getattr(w, k), f"{where}._work.{k}")


def acquire(a: Any, where: str) -> None:
    """An ``AcquireMacrosAgent``: its clustering vector and filter rebuilt from its config,
    every cluster id within the clusters, then the learner's checks."""
    d, km = a.discovery, a.kmeans
    try:
        a._derive_clustering()
    except (ConfigError, ValueError) as err:
        raise Damaged(f"{where}.discovery", str(err)) from None
    _need(km.dim == len(a._cidx) and km.threshold == d.cluster_threshold, f"{where}.kmeans",
          "is not of its clustering vector")  # fmt: skip
    _need(a.peaks.threshold == d.peak_threshold, f"{where}.peaks", "has another threshold")
    t, n = a.trajectories, km.n
    _need(t.k == d.k, f"{where}.trajectories.k", f"{t.k} is not discovery.k")
    for i, tr in enumerate(t.finished):
        _within(tr, -1, n, f"{where}.trajectories.finished[{i}]")
    _within(t.buffer[: int(t.length[0])], -1, n, f"{where}.trajectories.buffer")
    _need(len(a._current) == 1 and a._current[0] == a.current_cluster, f"{where}._current", "")
    _within([a.current_cluster, a._previous_cluster], -1, n, f"{where}.current_cluster")
    dim, n_obs = km.dim, len(a.names)
    _shape(a._ranges, (dim,), f"{where}._ranges")
    _need(bool(np.all(a._ranges > 0)) and np.isfinite(a._ranges).all(), f"{where}._ranges", "")
    _shape(a._eligible, (dim,), f"{where}._eligible")
    _shape(a._highs, (n_obs,), f"{where}._highs")
    _need(not np.isnan(a._highs).any(), f"{where}._highs", "holds NaN")
    for g, p in a._progress.items():
        ok = 0 <= g < n and 0 <= p.position < dim and p.direction in (-1, 1)
        _need(ok, f"{where}._progress[{g}]", f"{p} is not a direction through a cluster")
    from acquire_pymunk.discovery.config import GRAPH_SOURCES

    wants = d.subgoal_source in GRAPH_SOURCES
    _need((a.graph is not None) == wants, f"{where}.graph", f"does not fit {d.subgoal_source!r}")
    if a.graph is not None and len(a.graph.keys):
        _within(a.graph.edges(), 0, n, f"{where}.graph.keys")
    for m, sg in enumerate(a.bank.subgoals):
        if hasattr(sg, "current"):
            _need(sg.current is a._current, f"{where}.bank.subgoals[{m}]", "reads another cluster")
    for m, rec in enumerate(a.dropped):
        _need(rec._bank is None, f"{where}.dropped[{m}]", "is still in a bank")
    learner(a, where)
