"""Watkins's Q(λ) with replacing traces on the primitives' main values
(``LearningConfig.trace_decay``; Watkins 1989; Sutton 1996; Sutton & Barto 2018, §12.10).

The traces are a ring of the latest steps (``Workspace.trace_rows``, ``trace_e``): each entry is
one step's active main features of ``s``, the primitive taken there (the last column) and its
trace ``(γλ)^age``. A feature's trace is *replaced*, not accumulated: when ``(s, a)`` activates a
feature that an older entry holds for the same action, the older one's copy is struck out (-1).
A step's TD error ``δ = r + γ max_b Q(s', b) − Q(s, a)`` then moves every live weight by
``α/n · δ · e``; the traces decay by ``γλ`` after a greedy choice and are all cut after an
exploratory one (a choice whose value is below the best: Watkins's rule). With macros the
traced pairs are the primitives taken, also those a running macro takes (the primitives learn
on every step), and a step is greedy when the primitive taken, or the macro running, holds the
best value over the primitives and the available macros. The ring holds
``LearningConfig.trace_length`` steps, so a trace is dropped once it falls below
``TRACE_CUTOFF``. The state of the ring is ``I_TRACE_HEAD`` (the next entry) and ``I_TRACE_N``
(live entries).
"""

from __future__ import annotations

from acquire_pymunk._compiled import kernel
from acquire_pymunk.learning.kernels.records import G_TRACE, I_RUNNING, I_TRACE_HEAD, I_TRACE_N

__all__ = ["trace_after_choice", "trace_learn"]


@kernel(inline="always")
def _push(rows, e, si, phi, a):
    """``(s, a)``'s features join the ring with trace 1; older copies of them are struck out."""
    size, n = rows.shape[0], phi.shape[0]
    head, live = si[I_TRACE_HEAD], si[I_TRACE_N]
    for back in range(1, live + 1):
        h = (head - back) % size
        if rows[h, n] != a:
            continue
        for k in range(n):
            if rows[h, k] == phi[k]:  # feature k of one tiling sits in column k only
                rows[h, k] = -1
    for k in range(n):
        rows[head, k] = phi[k]
    rows[head, n] = a
    e[head] = 1.0
    si[I_TRACE_HEAD] = (head + 1) % size
    si[I_TRACE_N] = min(live + 1, size)


@kernel
def trace_learn(w, rows, e, si, phi, a, step_delta):
    """Push ``(s, a)``, then ``w += step_delta · e`` over every live trace (``step_delta`` is
    ``α/n · δ``; the newest entry's trace is 1, so it moves by ``step_delta`` exactly, as
    one-step Q-learning does)."""
    _push(rows, e, si, phi, a)
    size, n = rows.shape[0], phi.shape[0]
    head = si[I_TRACE_HEAD]
    for back in range(1, si[I_TRACE_N] + 1):
        h = (head - back) % size
        col = rows[h, n]
        delta = step_delta * e[h]
        for k in range(n):
            r = rows[h, k]
            if r >= 0:
                w[r, col] += delta


@kernel
def trace_after_choice(e, si, floats, q2, action, best, n_p):
    """After the next choice: every live trace decays by ``γλ`` if the choice was greedy, else
    all are cut (the ring's dead entries are left as they are: a push overwrites them).

    Greedy is judged against the target's ``best = max_b Q(s', b)`` over the primitives and the
    available macros: the primitive taken is the best, or the macro running from ``s'`` is (its
    primitive is then the greedy policy's). A learner without macros has ``best`` the best
    primitive and no macro running: Watkins's rule exactly."""
    running = si[I_RUNNING]
    if q2[action] < best and (running < 0 or q2[n_p + running] < best):
        si[I_TRACE_N] = 0
        return
    decay = floats[G_TRACE]
    size, head = e.shape[0], si[I_TRACE_HEAD]
    for back in range(1, si[I_TRACE_N] + 1):
        e[(head - back) % size] *= decay
