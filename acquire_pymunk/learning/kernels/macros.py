"""Macros in compiled code: where each may start and ends, how its values learn, its record.

The rules of the macros' main values (``Q(s, m)``) and of their own values (``Q_m(s, a)``), the
termination rule, and the replay of the macros' own updates are each one function here; the
step (``step.agent_step``) calls them in order.
"""

from __future__ import annotations

import numpy as np

from acquire_pymunk._compiled import kernel
from acquire_pymunk.learning.kernels import draws
from acquire_pymunk.learning.kernels.records import (
    I_END,
    I_REACHED,
    I_REPLAY_N,
    I_RUNNING,
    I_START,
    INIT_OUTSIDE,
    INIT_ROOM,
    INIT_ROOMS,
    INIT_SENSED,
    KIND_BAND,
    KIND_CLUSTER,
    MAX_ROOMS_SET,
    MS_EXECUTIONS,
    MS_RECENT,
    MS_SUCCESSES,
    RECENT_WEIGHT,
    SG_CLUSTER,
    SG_HIGH,
    SG_INITIATION,
    SG_KIND,
    SG_LOW,
    SG_ROOM,
    SG_ROOM_INDEX,
    SG_ROOMS,
    SG_SENSED,
    SG_VALUE_INDEX,
)
from acquire_pymunk.learning.kernels.values import (
    add_to_column,
    bank_learn,
    bank_values,
    column_sum,
    copy_into,
    touch_rows,
)

__all__ = [
    "intra_option_update",
    "macro_ends",
    "macro_status",
    "record_end",
    "record_start",
    "replay",
    "replay_store",
    "smdp_update",
    "subgoal_status",
]


@kernel
def subgoal_status(obs, current, sg_i, sg_f, m):
    """Macro ``m``'s status in ``obs``: ``(may start here, subgoal reached)``.

    - ``KIND_CLUSTER``: reached where the observation's cluster ``current`` is the subgoal
      cluster (the paper's subgoal);
    - ``KIND_BAND``: reached where ``low ≤ obs[value index] ≤ high`` and, if a room index is
      given (≥ 0), ``obs[room index] == room`` (the hand-coded doorways, the heading-free
      regions of discovered subgoals, the controls whose band is empty).

    A macro may start wherever its subgoal does not hold (``INIT_ANYWHERE``), a band macro
    with a room only inside it (``INIT_ROOM``) or only outside it (``INIT_OUTSIDE``), and a band
    macro (in any room) only where its entry reads below ``SG_SENSED`` (``INIT_SENSED``: a
    sensor at its declared upper bound sees nothing, e.g. no doorway on that side), or a band
    macro with a room only in the rooms of its set (``INIT_ROOMS``: bit ``r`` of ``SG_ROOMS``).
    """
    kind = sg_i[SG_KIND, m]
    if kind == KIND_CLUSTER:
        reached = sg_i[SG_CLUSTER, m] == current
        return not reached, reached
    if kind != KIND_BAND:  # never: MacroBank.add refuses any other kind (no raise in the
        return False, False  # hot path: it would make every caller check for an exception)
    ri = sg_i[SG_ROOM_INDEX, m]
    in_room = ri < 0 or obs[ri] == sg_i[SG_ROOM, m]
    x = obs[sg_i[SG_VALUE_INDEX, m]]
    inside = sg_f[SG_LOW, m] <= x and x <= sg_f[SG_HIGH, m]
    reached = in_room and inside
    initiation = sg_i[SG_INITIATION, m]
    if initiation == INIT_ROOM:
        return in_room and not inside, reached
    if initiation == INIT_OUTSIDE:
        return not in_room, reached
    if initiation == INIT_SENSED:
        return not reached and x < sg_f[SG_SENSED, m], reached
    if initiation == INIT_ROOMS:
        here = int(obs[ri])  # a shift past the int64's bits is undefined: rooms are bounded
        start = 0 <= here <= MAX_ROOMS_SET and (sg_i[SG_ROOMS, m] >> here) & 1 == 1
        return not reached and start, reached
    return not reached, reached


@kernel(inline="always")
def macro_status(obs, current, sg_i, sg_f, n_m, status):
    """Every macro's ``subgoal_status`` in ``obs`` into ``status[0]`` (may start) and
    ``status[1]`` (reached)."""
    for m in range(n_m):
        status[0, m], status[1, m] = subgoal_status(obs, current, sg_i, sg_f, m)


@kernel(inline="always")
def macro_ends(m, reached, age, timeout, interrupt, q_macro, best_next, margin, stats):
    """The termination rule of running macro ``m`` after ``age`` steps, in ``s'``: it ends in its
    subgoal or at the timeout; with interruption (Sutton, Singh, Precup & Ravindran 1998) also
    where another choice is worth more than continuing by more than ``margin``:
    ``max_b Q(s', b) > Q(s', m) + margin``. ``stats`` is every macro's record (``MacroStats``),
    for rules that judge a macro by it."""
    if reached or age >= timeout:
        return True
    return interrupt != 0 and best_next > q_macro + margin


@kernel(inline="always")
def record_start(m, si, stats):
    """Macro ``m`` starts: one more run in its record, and the event for the caller."""
    si[I_START] = m
    stats.ints[MS_EXECUTIONS, m] += 1


@kernel(inline="always")
def record_end(m, reached, si, stats):
    """Macro ``m`` ended, in its subgoal or not: its record and the event for the caller. The
    recent success rate is an exponential average, so early failures, while the macro's own
    policy is untrained, fade instead of condemning it."""
    si[I_END] = m
    si[I_REACHED] = 1 if reached else 0
    si[I_RUNNING] = -1
    stats.ints[MS_SUCCESSES, m] += 1 if reached else 0
    recent = stats.floats[MS_RECENT, m]
    stats.floats[MS_RECENT, m] = recent + RECENT_WEIGHT * ((1.0 if reached else 0.0) - recent)


@kernel(inline="always")
def smdp_update(w, touched, column_init, macro_phi, col, ncol, ret, age, gamma, best_next, step):
    """The paper's eq. 1 for the macro of column ``col``, started in ``s_t`` (features
    ``macro_phi``) and ended after ``n = age`` steps in ``s'``:
    ``Q(s_t, m) += α/n_f [Σ γⁱ r_{t+1+i} + γⁿ max_b Q(s', b) − Q(s_t, m)]``, where ``ret`` is the
    discounted return and ``n_f`` the number of active features."""
    touch_rows(w, touched, column_init, macro_phi, ncol)
    current = column_sum(w, macro_phi, col)
    target = ret + gamma ** np.float64(age) * best_next
    add_to_column(w, macro_phi, col, step * (target - current))


@kernel(inline="always")
def _greedy_takes(values, n, a):
    """Whether ``a`` is one of the greedy choices over ``values[:n]``."""
    va = values[a]
    for b in range(n):  # noqa: SIM110 (numba compiles no all() over a generator)
        if values[b] > va:
            return False
    return True


@kernel(inline="always")
def intra_option_update(w, phi, a, reward, gamma, step, n_p, n_m, could_start, reached, qm, q2,
                        best_next):  # fmt: skip
    """Intra-option learning of the macros' main values (Sutton, Precup & Singh 1998): on every
    step and for every macro ``m`` that could have started in ``s`` and whose own greedy policy
    takes ``a`` there (``Q_m(s, a) = max_c Q_m(s, c)``; ties count), running or not,
    ``Q(s, m) += α/n [r + γ U(s', m) − Q(s, m)]``, with ``U(s', m) = max_b Q(s', b)`` where
    ``m``'s subgoal holds in ``s'`` (it terminates there) and ``Q(s', m)`` elsewhere. ``qm``
    holds the macros' own values in ``s``; ``q2`` the main values in ``s'``."""
    for m in range(n_m):
        if could_start[m] and _greedy_takes(qm[m], n_p, a):
            col = n_p + m
            u = best_next if reached[m] else q2[col]
            current = column_sum(w, phi, col)
            add_to_column(w, phi, col, step * (reward + gamma * u - current))


@kernel(inline="always")
def replay_store(idx, idx_next, a, obs, current, si, replay_idx, replay_obs, replay_meta):
    """Store ``(s, a, s')`` in the macros' replay ring, over its oldest entry."""
    j = si[I_REPLAY_N] % replay_idx.shape[0]
    copy_into(replay_idx[j, 0], idx)
    copy_into(replay_idx[j, 1], idx_next)
    copy_into(replay_obs[j], obs)
    replay_meta[j, 0] = a
    replay_meta[j, 1] = current
    si[I_REPLAY_N] += 1


@kernel(inline="always")
def replay(bank_w, k, sg_i, sg_f, n_m, first, last, alpha, gamma, si, raw, rs, replay_idx,
           replay_obs, replay_meta, replay_status, replay_q):  # fmt: skip
    """Experience replay of the macros' own values (Lin 1992): ``k`` transitions drawn uniformly
    from the ring each get ``bank_learn``'s update of macros ``first..last-1`` again, with their
    subgoal tests and values in ``s'`` as they are now (so macros created later learn too)."""
    n = min(si[I_REPLAY_N], replay_idx.shape[0])
    for _ in range(k):
        r = draws.integers(raw, rs, n)
        macro_status(replay_obs[r], replay_meta[r, 1], sg_i, sg_f, n_m, replay_status)
        bank_values(bank_w, replay_idx[r, 1], sg_i, n_m, replay_q)
        bank_learn(bank_w, replay_idx[r, 0], sg_i, replay_meta[r, 0], replay_status[1], replay_q,
                   alpha, gamma, first, last)  # fmt: skip
