"""One agent step in compiled code: Macro Q-learning (the paper's eq. 1) and acQuire's clustering.

``agent_step`` learns from ``(s, a, r, s')`` and chooses the next action, in this order (all
targets use the weights as they were before this step's updates):

1. ``_observe``: acQuire's cluster of ``s'`` (before the clusters move), every macro's status in
   ``s'``, the main values in ``s'`` and their best over the primitives and available macros;
2. ``_learn_primitive``: ``Q(s, a) += α/n [r + γ max_b Q(s', b) − Q(s, a)]``, also while a macro
   runs (with ``trace_decay``, Watkins's Q(λ): every traced ``(s, a)`` moves by that times its
   trace, ``kernels.traces``);
3. ``macros.intra_option_update`` (``macro_values = "intra_option"``);
4. ``_learn_macros_own``: every macro's own values, off-policy, then their replay;
5. ``_end_running``: the running macro's termination and, with ``smdp``, eq. 1;
6. ``_cluster``: acQuire's k-means update, and the macros' greedy wins (the ``auto`` filter);
7. ``choice.choose_action`` (then the traces decay, or are cut after a choice that is not greedy).

The state comes in the records of :data:`~.records.STEP_RECORDS`; events (a macro ended or
started) are left in the state for the caller.
"""

from __future__ import annotations

import numpy as np

from acquire_pymunk._compiled import kernel
from acquire_pymunk.learning.kernels.choice import choose_action
from acquire_pymunk.learning.kernels.clusters import cluster_update, grid_nearest
from acquire_pymunk.learning.kernels.macros import (
    intra_option_update,
    macro_ends,
    macro_status,
    record_end,
    replay,
    replay_store,
    smdp_update,
)
from acquire_pymunk.learning.kernels.records import (
    ACT_FEATURES,
    ACT_VALUES,
    BAD_OBSERVATION,
    C_COUNT_WINS,
    C_INTERRUPT,
    C_MACRO_VALUES,
    C_NP,
    C_REPLAY,
    C_TIMEOUT,
    C_TRACES,
    F_RETURN,
    G_GAMMA,
    G_INV_CELL,
    G_MACRO_ALPHA,
    G_MACRO_GAMMA,
    G_MARGIN,
    G_STEP,
    G_THRESHOLD,
    I_ACTION,
    I_AGE,
    I_CLUSTER,
    I_END,
    I_NCLUSTERS,
    I_NCOL,
    I_REACHED,
    I_RUNNING,
    I_START,
    I_T,
    MODE_ACT,
    MODE_CLUSTER,
    MODE_FROZEN,
    MS_AVAILABLE,
    MS_GREEDY_WINS,
    MV_INTRA,
    MV_SMDP,
    N_CONFIG_FLOAT,
)
from acquire_pymunk.learning.kernels.tiles import code_observation
from acquire_pymunk.learning.kernels.traces import trace_after_choice, trace_learn
from acquire_pymunk.learning.kernels.values import (
    add_to_column,
    bank_learn,
    bank_values,
    column_sum,
    copy_into,
    row_sums,
    touch_rows,
)

__all__ = ["agent_act", "agent_step", "refuses"]


@kernel(inline="always")
def refuses(obs, reward, floats):
    """Whether the step must refuse its input: a reward that is not finite, or an observation
    of another length than its bounds (``floats`` from ``N_CONFIG_FLOAT``, lows then highs) or
    with an entry outside them (a NaN is outside any bounds). Checked before anything is read,
    so no entry ever becomes an index out of an array, and nothing changes."""
    if reward - reward != 0.0:  # NaN or ±inf
        return True
    n = (floats.shape[0] - N_CONFIG_FLOAT) // 2
    if obs.shape[0] != n:
        return True
    for k in range(n):
        if not (floats[N_CONFIG_FLOAT + k] <= obs[k] <= floats[N_CONFIG_FLOAT + n + k]):
            return True
    return False


@kernel(inline="always")
def _nearest_cluster(obs, settings, si, clusters):
    """acQuire's clustering vector of ``obs`` and its nearest centre ``(j, d2)``, searched from
    the last step's cluster."""
    c = clusters
    for k in range(c.cidx.shape[0]):
        c.vec[k] = obs[c.cidx[k]] * c.cweight[k]
    kf = settings.floats
    hint = si[I_CLUSTER] if 0 <= si[I_CLUSTER] < si[I_NCLUSTERS] else -1
    return grid_nearest(c.centres, c.vec, c.grid_dims, kf[G_INV_CELL], c.head, c.links, c.q,
                        kf[G_THRESHOLD], hint)  # fmt: skip


@kernel(inline="always")
def _best(q2, n_p, n_m, available):
    """``max(max_b Q(s', b) over primitives, the best primitive)``: the max over the primitives
    and the macros available in ``s'``, and over the primitives alone."""
    best_p = q2[0]
    for j in range(1, n_p):
        if q2[j] > best_p:
            best_p = q2[j]
    best_next = best_p
    if n_m:
        best_m = -np.inf
        for m in range(n_m):
            if available[m] and q2[n_p + m] > best_m:
                best_m = q2[n_p + m]
        best_next = max(best_p, best_m)
    return best_next, best_p


@kernel(inline="always")
def _observe(obs, cluster_mode, settings, si, values, coding, work, subgoals, clusters, n_m):
    """Step 1: ``s'``'s cluster (``current``, -1 for a vector that founds one), every macro's
    status in ``s'`` (keeping whether it could have started in ``s``), the main values ``q2``;
    returns ``(current, j_near, d_near, best_next, best_p)``."""
    j_near, d_near, current = -1, np.inf, -1
    if cluster_mode:
        j_near, d_near = _nearest_cluster(obs, settings, si, clusters)
        current = j_near if d_near <= settings.floats[G_THRESHOLD] else -1
    status = work.status
    if n_m:
        for m in range(n_m):
            status[2, m] = status[0, m]
        macro_status(obs, current, subgoals.ints, subgoals.floats, n_m, status)
    w, touched, column_init, _ = values
    code_observation(obs, coding, work.phi2)
    touch_rows(w, touched, column_init, work.phi2, si[I_NCOL])
    row_sums(w, work.phi2, si[I_NCOL], work.q2)
    best_next, best_p = _best(work.q2, settings.ints[C_NP], n_m, status[0])
    return current, j_near, d_near, best_next, best_p


@kernel(inline="always")
def _learn_primitive(values, work, si, a, reward, gamma, step, best_next, traces):
    """Step 2: Q-learning of the primitive taken: one-step, or Watkins's Q(λ) with ``traces``."""
    w, touched, column_init, _ = values
    phi = work.phi
    touch_rows(w, touched, column_init, phi, si[I_NCOL])
    current = column_sum(w, phi, a)
    delta = step * (reward + gamma * best_next - current)
    if traces:
        trace_learn(w, work.trace_rows, work.trace_e, si, phi, a, delta)
    else:
        add_to_column(w, phi, a, delta)


@kernel(inline="always")
def _learn_macros_own(obs, a, current, settings, si, raw, rs, values, macro_coding, work,
                      subgoals, n_m, learn):  # fmt: skip
    """Step 4: every macro's own values learn from ``(s, a, s')`` (off-policy, the running one's
    and every other's), then ``C_REPLAY`` stored transitions are replayed; ``qm2`` becomes the
    macros' own values in ``s'`` (all that is done without ``learn``)."""
    ki, kf = settings.ints, settings.floats
    code_observation(obs, macro_coding, work.phi2_m)
    bank_values(values.bank_w, work.phi2_m, subgoals.ints, n_m, work.qm2)
    if not learn:
        return
    first, last = 0, n_m
    bank_learn(values.bank_w, work.phi_m, subgoals.ints, a, work.status[1], work.qm2,
               kf[G_MACRO_ALPHA], kf[G_MACRO_GAMMA], first, last)  # fmt: skip
    if ki[C_REPLAY] > 0:
        replay_store(work.phi_m, work.phi2_m, a, obs, current, si, work.replay_idx,
                     work.replay_obs, work.replay_meta)  # fmt: skip
        replay(values.bank_w, ki[C_REPLAY], subgoals.ints, subgoals.floats, n_m, first, last,
               kf[G_MACRO_ALPHA], kf[G_MACRO_GAMMA], si, raw, rs, work.replay_idx,
               work.replay_obs, work.replay_meta, work.replay_status, work.replay_q)  # fmt: skip


@kernel(inline="always")
def _end_running(reward, settings, si, sf, values, work, stats, best_next, running, learn):
    """Step 5: the running macro gains the reward in its return; if it ends (``macro_ends``),
    its SMDP update (eq. 1) unless its values learn intra-option only (or without ``learn``),
    and its record."""
    ki, kf = settings.ints, settings.floats
    gamma = kf[G_GAMMA]
    m = running
    sf[F_RETURN] += gamma ** np.float64(si[I_AGE]) * reward
    si[I_AGE] += 1
    done = work.status[1, m]
    col = ki[C_NP] + m
    if macro_ends(m, done, si[I_AGE], ki[C_TIMEOUT], ki[C_INTERRUPT], work.q2[col], best_next,
                  kf[G_MARGIN], stats):  # fmt: skip
        if learn and ki[C_MACRO_VALUES] != MV_INTRA:
            w, touched, column_init, _ = values
            smdp_update(w, touched, column_init, work.macro_phi, col, si[I_NCOL], sf[F_RETURN],
                        si[I_AGE], gamma, best_next, kf[G_STEP])  # fmt: skip
        record_end(m, done, si, stats)


@kernel(inline="always")
def _cluster(settings, si, work, stats, clusters, j_near, d_near, best_p, n_m):
    """Step 6: the k-means update of ``s'``'s vector, and the macros' availability and greedy
    wins when the filter counts them."""
    c = clusters
    kf = settings.floats
    si[I_CLUSTER], si[I_NCLUSTERS] = cluster_update(
        c.centres, c.counts, si[I_NCLUSTERS], c.vec, j_near, d_near, kf[G_THRESHOLD],
        c.grid_dims, kf[G_INV_CELL], c.head, c.links, c.q,
    )  # fmt: skip
    if settings.ints[C_COUNT_WINS] and n_m:
        n_p = settings.ints[C_NP]
        for m in range(n_m):
            if work.status[0, m]:
                stats.ints[MS_AVAILABLE, m] += 1
                if work.q2[n_p + m] > best_p:
                    stats.ints[MS_GREEDY_WINS, m] += 1


@kernel
def agent_step(obs, reward, mode, settings, state, stream, values, coding, macro_coding, work,
               subgoals, stats, clusters):  # fmt: skip
    """One step (the module docstring's 1-7) from ``s`` to ``s' = obs`` with ``reward``; the
    next action, or -1 without ``MODE_ACT`` (the caller then chooses, with ``agent_act``).
    With ``MODE_FROZEN`` steps 2-4 and 6 and the SMDP update are skipped (nothing learns)."""
    if refuses(obs, reward, settings.floats):
        return BAD_OBSERVATION
    si, sf = state
    raw, rs = stream
    ki, kf = settings.ints, settings.floats
    n_p = ki[C_NP]
    n_m = si[I_NCOL] - n_p
    a = si[I_ACTION]
    si[I_T] += 1
    si[I_END] = -1
    si[I_REACHED] = 0
    si[I_START] = -1
    cluster_mode = (mode & MODE_CLUSTER) != 0
    learn = (mode & MODE_FROZEN) == 0
    current, j_near, d_near, best_next, best_p = _observe(
        obs, cluster_mode, settings, si, values, coding, work, subgoals, clusters, n_m
    )
    traces = learn and ki[C_TRACES] != 0
    if learn:
        _learn_primitive(values, work, si, a, reward, kf[G_GAMMA], kf[G_STEP], best_next,
                         traces)  # fmt: skip
    running = si[I_RUNNING]
    if learn and n_m and ki[C_MACRO_VALUES] != MV_SMDP:  # qm2 still holds Q_m(s, ·)
        intra_option_update(values.w, work.phi, a, reward, kf[G_GAMMA], kf[G_STEP], n_p, n_m,
                            work.status[2], work.status[1], work.qm2, work.q2,
                            best_next)  # fmt: skip
    if n_m:
        _learn_macros_own(obs, a, current, settings, si, raw, rs, values, macro_coding, work,
                          subgoals, n_m, learn)  # fmt: skip
        if running >= 0:
            _end_running(reward, settings, si, sf, values, work, stats, best_next, running,
                         learn)  # fmt: skip
        copy_into(work.phi_m, work.phi2_m)
    copy_into(work.phi, work.phi2)
    if cluster_mode and learn:
        _cluster(settings, si, work, stats, clusters, j_near, d_near, best_p, n_m)
    elif cluster_mode:  # the clusters stay put: s' is in its nearest one within the threshold
        si[I_CLUSTER] = current
    if not (mode & MODE_ACT):
        return -1
    nxt = choose_action(settings, si, sf, raw, rs, work.q2, work.qm2, work, stats, work.status[0],
                        n_p, n_m, si[I_RUNNING])  # fmt: skip
    if traces:
        trace_after_choice(work.trace_e, si, kf, work.q2, nxt, best_next, n_p)
    return nxt


@kernel
def agent_act(obs, mode, settings, state, stream, values, coding, macro_coding, work, subgoals,
              stats, clusters):  # fmt: skip
    """Choose the next action outside a learning step: the first one (``ACT_FEATURES |
    ACT_VALUES``), or after discovery changed the macros (``ACT_VALUES``). Without
    ``ACT_VALUES`` it chooses from the values and the macros' status ``agent_step`` left; with
    it, both are recomputed in ``obs`` (a cluster subgoal compares with ``I_CLUSTER``, the
    cluster after this step's k-means update). A choice without ``ACT_FEATURES`` is the one of a
    learning step ``agent_step`` left to it: the traces then decay or are cut as after its own."""
    if refuses(obs, 0.0, settings.floats):
        return BAD_OBSERVATION
    si, sf = state
    raw, rs = stream
    w, touched, column_init, bank_w = values
    n_p = settings.ints[C_NP]
    ncol = si[I_NCOL]
    n_m = ncol - n_p
    si[I_START] = -1
    if mode & ACT_FEATURES:
        # both codings, with or without macros: agent_step updates phi_m only while there are
        # macros, so a first macro created later starts from these (kept as it was)
        code_observation(obs, coding, work.phi)
        code_observation(obs, macro_coding, work.phi_m)
    if mode & ACT_VALUES:
        touch_rows(w, touched, column_init, work.phi, ncol)
        row_sums(w, work.phi, ncol, work.q2)
        if n_m:
            bank_values(bank_w, work.phi_m, subgoals.ints, n_m, work.qm2)
            macro_status(obs, si[I_CLUSTER], subgoals.ints, subgoals.floats, n_m, work.status)
    nxt = choose_action(settings, si, sf, raw, rs, work.q2, work.qm2, work, stats, work.status[0],
                        n_p, n_m, si[I_RUNNING])  # fmt: skip
    if settings.ints[C_TRACES] and not mode & ACT_FEATURES:  # the choice of a learning step
        best_next, _ = _best(work.q2, n_p, n_m, work.status[0])
        trace_after_choice(work.trace_e, si, settings.floats, work.q2, nxt, best_next, n_p)
    return nxt
