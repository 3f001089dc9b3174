"""The choice in compiled code: the running macro's greedy action, else ε-greedy over the
primitives and the available macros (ε's random choice among the primitives alone, with
``exploration = "primitives"``), ties broken at random."""

from __future__ import annotations

from acquire_pymunk._compiled import kernel
from acquire_pymunk.learning.kernels import draws
from acquire_pymunk.learning.kernels.macros import record_start
from acquire_pymunk.learning.kernels.records import (
    C_EXPLORE,
    EXPLORE_PRIMITIVES,
    F_RETURN,
    G_EPSILON,
    I_ACTION,
    I_AGE,
    I_FORCE,
    I_RUNNING,
)
from acquire_pymunk.learning.kernels.values import copy_into

__all__ = ["choose_action", "greedy"]


@kernel
def greedy(values, n, raw, rs, ties):
    """The index of the largest of ``values[:n]``: the only one, or a random one of the tied."""
    best = values[0]
    for j in range(1, n):
        if values[j] > best:
            best = values[j]
    k = 0
    for j in range(n):
        if values[j] == best:
            ties[k] = j
            k += 1
    if k == 1:
        return ties[0]
    return ties[draws.integers(raw, rs, k)]


@kernel(inline="always")
def _candidates(options, n_p, n_m, available):
    """The columns one may choose: every primitive, then the available macros; their count."""
    n_o = 0
    for j in range(n_p):
        options[n_o] = j
        n_o += 1
    for m in range(n_m):
        if available[m]:
            options[n_o] = n_p + m
            n_o += 1
    return n_o


@kernel(inline="always")
def choose_action(settings, si, sf, raw, rs, q2, qm2, work, stats, available, n_p, n_m, running):
    """The next primitive action: the running macro's greedy one, else ε-greedy over the
    primitives and the available macros (ties at random, a scripted choice first: ``I_FORCE``).
    With ``EXPLORE_PRIMITIVES`` the random choice is among the primitives only, so a macro
    starts only as the greedy choice: a random macro is a commitment of up to its timeout, not
    one step. A macro chosen starts now, in ``s'``: it remembers the features it started from."""
    if running >= 0:
        action = greedy(qm2[running], n_p, raw, rs, work.ties)
    else:
        options = work.options
        n_o = _candidates(options, n_p, n_m, available)
        if si[I_FORCE] >= 0:  # MacroQAgent.force_choices: no draw
            col = si[I_FORCE]
            si[I_FORCE] = -1
        elif draws.random(raw, rs) < settings.floats[G_EPSILON]:
            n_draw = n_p if settings.ints[C_EXPLORE] == EXPLORE_PRIMITIVES else n_o
            col = options[draws.integers(raw, rs, n_draw)]  # the primitives come first
        else:
            scratch = work.choice
            for k in range(n_o):
                scratch[k] = q2[options[k]]
            col = options[greedy(scratch, n_o, raw, rs, work.ties)]
        if col < n_p:
            action = col
        else:
            m = col - n_p
            si[I_RUNNING] = m
            copy_into(work.macro_phi, work.phi)
            sf[F_RETURN] = 0.0
            si[I_AGE] = 0
            record_start(m, si, stats)
            action = greedy(qm2[m], n_p, raw, rs, work.ties)
    si[I_ACTION] = action
    return action
