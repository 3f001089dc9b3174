"""The compiled step's records: NamedTuples of arrays, their slots, and the codes of the switches.

An agent's whole state lives in these arrays; the Python classes hold views of them, so the state
has one home. :data:`STEP_RECORDS` is the order in which ``agent_step`` and ``agent_act`` take the
records (``boundary`` builds its flat entry points from it).

Switches are Literals; each value's code is its position in the Literal (:func:`switch_code`), the
one place where a value is checked, so an unknown one is a ``ConfigError``, never a fallback.
"""

from __future__ import annotations

from typing import Any, Literal, NamedTuple

import numpy as np

from acquire_pymunk._checks import check_choice as switch_code

__all__ = [
    "STEP_RECORDS",
    "WORKSPACE_KEPT",
    "Clusters",
    "Coding",
    "Exploration",
    "Initiation",
    "MacroStats",
    "MacroValues",
    "Settings",
    "State",
    "Stream",
    "SubgoalKind",
    "Subgoals",
    "Values",
    "Workspace",
    "build_settings",
    "new_state",
    "observation_bounds",
    "switch_code",
]


MacroValues = Literal["smdp", "intra_option"]
"""How the macros' main values learn (``LearningConfig.macro_values``)."""
MV_SMDP, MV_INTRA = range(2)
Exploration = Literal["all", "primitives"]
"""What ε's random choice draws from (``LearningConfig.exploration``)."""
EXPLORE_ALL, EXPLORE_PRIMITIVES = range(2)
SubgoalKind = Literal["cluster", "band"]
"""What the compiled test of a subgoal reads (``SubgoalCode.kind``)."""
KIND_CLUSTER, KIND_BAND = range(2)
Initiation = Literal["anywhere", "room", "outside", "sensed", "rooms"]
"""Where a band macro may start: wherever its subgoal does not hold, only inside its room, only
outside it, only where its entry reads below ``SG_SENSED`` (its sensor sees something there:
e.g. a doorway on that side of the room), or only in the rooms of a set (``SG_ROOMS``)."""
INIT_ANYWHERE, INIT_ROOM, INIT_OUTSIDE, INIT_SENSED, INIT_ROOMS = range(5)
MAX_ROOMS_SET = 62
"""The highest room number a set of rooms (``SG_ROOMS``, a bit mask in an int64) may hold."""

# Settings: written once, at construction (``settings.build_settings``)
C_NP, C_TIMEOUT, C_OFF_POLICY, C_INTERRUPT, C_MACRO_VALUES, C_REPLAY, C_COUNT_WINS = range(7)
C_EXPLORE, C_TRACES = 7, 8
N_CONFIG_INT = 9
G_STEP, G_MACRO_ALPHA, G_GAMMA, G_MACRO_GAMMA, G_EPSILON, G_MARGIN = range(6)
G_THRESHOLD, G_INV_CELL, G_TRACE = 6, 7, 8
N_CONFIG_FLOAT = 9
# State: what changes step by step, and the last call's events
I_T, I_ACTION, I_RUNNING, I_AGE, I_NCOL, I_CLUSTER, I_NCLUSTERS, I_FORCE = range(8)
I_END, I_REACHED, I_START = 8, 9, 10
"""Events of the last call: the macro that ended (or -1), whether in its subgoal, the macro that
started (or -1)."""
I_REPLAY_N = 11
"""How many transitions the macros' replay memory has stored."""
I_TRACE_HEAD, I_TRACE_N = 12, 13
"""The eligibility traces' ring (``kernels.traces``): its next entry, its live entries."""
N_STATE_INT = 14
F_RETURN = 0
"""The running macro's discounted return so far."""
N_STATE_FLOAT = 1
# Subgoals: one column per macro
SG_KIND, SG_CLUSTER, SG_ROOM, SG_ROOM_INDEX, SG_VALUE_INDEX, SG_INITIATION = range(6)
SG_TILE_FIRST, SG_TILE_LAST = 6, 7
"""The tilings of the macros' coding that the macro's own values read: ``first..last-1``."""
SG_ROOMS = 8
"""With ``INIT_ROOMS``: the rooms the macro may start in, bit ``r`` for room ``r``."""
N_SG_INT = 9
SG_LOW, SG_HIGH, SG_SENSED = 0, 1, 2
N_SG_FLOAT = 3
# MacroStats: one column per macro
MS_EXECUTIONS, MS_SUCCESSES, MS_AVAILABLE, MS_GREEDY_WINS = range(4)
N_MS_INT = 4
MS_RECENT = 0
"""An exponential average (weight 0.1) of whether the macro's last runs reached its subgoal."""
N_MS_FLOAT = 1
RECENT_WEIGHT = 0.1
"""How fast ``MS_RECENT`` forgets: about the last ten runs count."""

BAD_OBSERVATION = -2
"""What ``agent_step`` and ``agent_act`` return for an observation they refuse (nothing changed)."""
MODE_ACT, MODE_CLUSTER, MODE_FROZEN = 1, 2, 16
"""``agent_step``: choose the next action; cluster the observation (acQuire); learn nothing
(evaluation: values, macros and clusters stay as they are; macros still run and end)."""
ACT_FEATURES, ACT_VALUES = 4, 8
"""``agent_act``: code the observation into the current features first; recompute the values
before choosing."""


class Settings(NamedTuple):
    """The configuration as the compiled step reads it (set once, at construction)."""

    ints: np.ndarray
    """Rows ``C_*``: primitives, macro timeout, 1 (off-policy macros), interruption, how macro values
    learn, transitions replayed per step, whether to count the macros' greedy wins, what ε's
    random choice draws from, whether the primitives learn with eligibility traces."""
    floats: np.ndarray
    """Rows ``G_*``: α and α_m per active feature, γ, γ_m, ε, the interruption margin, the
    cluster threshold, the cluster grid's inverse cell size, the traces' decay γλ; then, from ``N_CONFIG_FLOAT``, the
    lowest value of every observation entry and then the highest (``observation_bounds``): the
    step refuses an observation of another length, or with an entry outside these or not
    finite (``BAD_OBSERVATION``), before it reads anything. (One array, not two: every array
    a compiled call takes costs its dispatch about 75 ns.)"""


class State(NamedTuple):
    """What changes step by step (``I_*``, ``F_*``)."""

    ints: np.ndarray
    floats: np.ndarray


class Stream(NamedTuple):
    """The agent's random stream (``rng.RandomStream``): raw outputs and the read state."""

    raw: np.ndarray
    pos: np.ndarray


class Coding(NamedTuple):
    """A tile coder's tables (``TileCoder.packed``)."""

    floats: np.ndarray
    """``(4, tilings, variables)``: low, scale, offset, top."""
    ints: np.ndarray
    """``(2, tilings, variables)``: the observation entry gathered, the mixed-radix stride."""
    tilings: np.ndarray
    """``(2, tilings)``: whether the codes fit (exact), the tiling's first feature."""
    hashing: np.ndarray
    """``(2, tilings)``, unsigned: the tiling's memory and its hash salt."""


class Values(NamedTuple):
    """The learnt weights."""

    w: np.ndarray
    """Main values ``(features, columns)``: primitives, then one column per macro."""
    touched: np.ndarray
    """Per main feature row, whether it holds its columns' initial weights yet."""
    column_init: np.ndarray
    """Per column, the weight an untouched row starts with."""
    bank_w: np.ndarray
    """The macros' own values ``(macro features, macros, primitives)`` (``MacroBank._rows``)."""


class Workspace(NamedTuple):
    """One step's features, values and buffers, and the macros' replay memory."""

    phi: np.ndarray
    """Active main features of ``s`` (then of ``s'``)."""
    phi_m: np.ndarray
    """Active macro features of ``s`` (then of ``s'``)."""
    macro_phi: np.ndarray
    """Active main features where the running macro started."""
    phi2: np.ndarray
    phi2_m: np.ndarray
    """Features of ``s'`` while ``phi``, ``phi_m`` still hold ``s``'s."""
    q2: np.ndarray
    """Main values in ``s'`` (before this step's updates)."""
    qm2: np.ndarray
    """Every macro's own values in ``s'`` (before this step's updates), ``(macros, primitives)``."""
    status: np.ndarray
    """Per macro (columns): may start in ``s'``, reached in ``s'``, could have started in ``s``."""
    options: np.ndarray
    ties: np.ndarray
    choice: np.ndarray
    """Buffers of the choice: the candidate columns, tied maxima, the candidates' values."""
    replay_idx: np.ndarray
    """The replay ring (kept from step to step): ``(memory, 2, macro features)``, the active
    macro features of ``s`` and of ``s'``..."""
    replay_obs: np.ndarray
    """... ``(memory, observation)``, ``s'`` itself (its subgoal tests are made at replay, so
    that macros created later learn from it too) ..."""
    replay_meta: np.ndarray
    """... and ``(memory, 2)``: the action taken, the cluster of ``s'``."""
    replay_status: np.ndarray
    replay_q: np.ndarray
    """Buffers of a replayed transition: the macros' status in its ``s'`` and their values."""
    trace_rows: np.ndarray
    """The eligibility traces' ring (kept from step to step; ``kernels.traces``): ``(steps,
    main features + 1)``, each step's active main features (-1 where a later step replaced the
    trace) and the primitive taken ..."""
    trace_e: np.ndarray
    """... and ``(steps,)``, each entry's trace ``(γλ)^age``."""


WORKSPACE_KEPT = ("phi", "phi_m", "macro_phi", "replay_idx", "replay_obs", "replay_meta",
                  "trace_rows", "trace_e")  # fmt: skip
"""The fields of a ``Workspace`` kept from step to step (the others are one step's buffers)."""


class Subgoals(NamedTuple):
    """Every macro's subgoal as ``subgoal_status`` tests it (``MacroBank.subgoal_codes``)."""

    ints: np.ndarray
    """``(N_SG_INT, macros)``: rows ``SG_KIND`` … ``SG_INITIATION``, ``SG_TILE_FIRST``,
    ``SG_TILE_LAST``, ``SG_ROOMS``."""
    floats: np.ndarray
    """``(N_SG_FLOAT, macros)``: the band's low and high, and the reading below which a
    ``sensed`` band macro may start."""


class MacroStats(NamedTuple):
    """Every macro's record, kept by the compiled step (``MacroBank.stats``)."""

    ints: np.ndarray
    """``(N_MS_INT, macros)``: runs started, runs that reached the subgoal, steps it was
    available, available steps its main value beat every primitive's (``C_COUNT_WINS``)."""
    floats: np.ndarray
    """``(N_MS_FLOAT, macros)``: the recent success rate (``MS_RECENT``)."""


class Clusters(NamedTuple):
    """acQuire's adaptive k-means and its grid index (size-1 placeholders for agents that do
    not cluster)."""

    centres: np.ndarray
    counts: np.ndarray
    cidx: np.ndarray
    """Observation entries of the clustering vector."""
    cweight: np.ndarray
    """Their weights."""
    vec: np.ndarray
    """The current clustering vector."""
    grid_dims: np.ndarray
    head: np.ndarray
    links: np.ndarray
    q: np.ndarray
    """The grid index of the centres (``clusters.grid_*``)."""


STEP_RECORDS: tuple[tuple[str, type], ...] = (
    ("settings", Settings),
    ("state", State),
    ("stream", Stream),
    ("values", Values),
    ("coding", Coding),
    ("macro_coding", Coding),
    ("work", Workspace),
    ("subgoals", Subgoals),
    ("stats", MacroStats),
    ("clusters", Clusters),
)
"""The records ``agent_step`` and ``agent_act`` take after their leading arguments, in order."""


def build_settings(
    config: Any,
    n_primitives: int,
    n_active: int,
    n_macro_active: int,
    bounds: np.ndarray,
    *,
    threshold: float = 0.0,
    inv_cell: float = 0.0,
    count_wins: bool = False,
) -> Settings:
    """The one place the compiled step's settings are written, from a ``LearningConfig``.

    Args:
        config: the learning parameters.
        n_primitives: primitive actions.
        n_active, n_macro_active: active features of the main and the macros' coding (the step
            sizes are split over them).
        bounds: ``(2, observation)``, the admissible range of each observation entry.
        threshold, inv_cell: acQuire's cluster threshold and the inverse cell size of its grid.
        count_wins: count every macro's availability and greedy wins (the ``auto`` filter).
    """
    ints = np.zeros(N_CONFIG_INT, dtype=np.int64)
    floats = np.zeros(N_CONFIG_FLOAT)
    ints[C_NP] = n_primitives
    ints[C_TIMEOUT] = config.macro_timeout
    ints[C_OFF_POLICY] = 1  # every macro learns from every transition (a kept slot: the
    # on-policy alternative, never measured, left the package)
    ints[C_INTERRUPT] = config.interruption
    ints[C_MACRO_VALUES] = switch_code("macro_values", config.macro_values, MacroValues)
    ints[C_REPLAY] = config.macro_replay
    ints[C_COUNT_WINS] = count_wins
    ints[C_EXPLORE] = switch_code("exploration", config.exploration, Exploration)
    ints[C_TRACES] = config.trace_decay > 0.0
    floats[G_STEP] = config.alpha / n_active
    floats[G_MACRO_ALPHA] = config.macro_alpha  # split per macro over the tilings it reads
    floats[G_GAMMA] = config.gamma
    floats[G_MACRO_GAMMA] = config.macro_gamma
    floats[G_EPSILON] = config.epsilon
    floats[G_MARGIN] = config.interruption_margin
    floats[G_THRESHOLD] = threshold
    floats[G_INV_CELL] = inv_cell
    floats[G_TRACE] = config.gamma * config.trace_decay
    bounds = np.asarray(bounds, dtype=np.float64)
    return Settings(ints, np.concatenate([floats, bounds[0], bounds[1]]))


def observation_bounds(settings: Settings) -> np.ndarray:
    """``(2, observation)``: the bounds ``build_settings`` wrote after the ``G_*`` rows."""
    b = settings.floats[N_CONFIG_FLOAT:]
    return b.reshape(2, b.shape[0] // 2)


def new_state(n_primitives: int) -> State:
    """A fresh agent's state: no macro running, no cluster, no scripted choice."""
    ints = np.zeros(N_STATE_INT, dtype=np.int64)
    ints[I_RUNNING] = ints[I_FORCE] = ints[I_CLUSTER] = -1
    ints[I_NCOL] = n_primitives
    return State(ints, np.zeros(N_STATE_FLOAT))
