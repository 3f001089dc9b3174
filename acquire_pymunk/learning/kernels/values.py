"""Linear action values in compiled code: sums over the active features and TD updates.

The sums add in NumPy's orders, so that the numbers are those the NumPy code of earlier versions
gave (the golden digests pin them): an axis-0 sum adds the rows in sequence from the first; a 1-D
sum is sequential from 0.0 below 8 terms and pairwise over 8 lanes from 8 on (``column_sum``).
"""

from __future__ import annotations

from acquire_pymunk._compiled import kernel
from acquire_pymunk.learning.kernels.records import SG_TILE_FIRST, SG_TILE_LAST

__all__ = [
    "add_to_column",
    "bank_learn",
    "bank_values",
    "column_sum",
    "copy_into",
    "row_sums",
    "touch_rows",
]


@kernel(inline="always")
def copy_into(dst, src):
    """``dst[:] = src`` for 1-D arrays of one length, without a temporary (the compiled loop runs
    without numba's allocator)."""
    for k in range(src.shape[0]):
        dst[k] = src[k]


@kernel
def row_sums(w, idx, n, out):
    """``w[idx, :n].sum(axis=0)``: every action's value, the first row then the others in order."""
    first = idx[0]
    for j in range(n):
        out[j] = w[first, j]
    for k in range(1, idx.shape[0]):
        r = idx[k]
        for j in range(n):
            out[j] += w[r, j]
    return out


@kernel
def column_sum(w, rows, col):
    """``Σ_k w[rows[k], col]``: one action's value, added as NumPy adds a 1-D array."""
    n = rows.shape[0]
    if n < 8:
        res = 0.0
        for k in range(n):
            res += w[rows[k], col]
        return res
    r0, r1, r2, r3 = w[rows[0], col], w[rows[1], col], w[rows[2], col], w[rows[3], col]
    r4, r5, r6, r7 = w[rows[4], col], w[rows[5], col], w[rows[6], col], w[rows[7], col]
    i = 8
    while i + 8 <= n:
        r0 += w[rows[i], col]
        r1 += w[rows[i + 1], col]
        r2 += w[rows[i + 2], col]
        r3 += w[rows[i + 3], col]
        r4 += w[rows[i + 4], col]
        r5 += w[rows[i + 5], col]
        r6 += w[rows[i + 6], col]
        r7 += w[rows[i + 7], col]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += w[rows[i], col]
        i += 1
    return res


@kernel
def add_to_column(w, rows, col, delta):
    """The TD update of one action: ``w[rows, col] += delta`` (delta = α/n · TD error)."""
    for k in range(rows.shape[0]):
        w[rows[k], col] += delta


@kernel
def touch_rows(w, touched, column_init, rows, ncol):
    """Give the rows not yet used their columns' initial weights (values start lazily)."""
    for k in range(rows.shape[0]):
        r = rows[k]
        if not touched[r]:
            for j in range(ncol):
                w[r, j] = column_init[j]
            touched[r] = 1


@kernel
def bank_values(w, idx, sg_i, m, out):
    """``w[idx, :m, :].sum(axis=0)``: the own values of macros ``0..m-1``, ``(m, primitives)``;
    macro ``b`` sums only the features of the tilings it reads (``sg_i``'s rows
    ``SG_TILE_FIRST``, ``SG_TILE_LAST``: every tiling, unless the coding says otherwise)."""
    n_a = w.shape[2]
    for b in range(m):
        t0, t1 = sg_i[SG_TILE_FIRST, b], sg_i[SG_TILE_LAST, b]
        first = idx[t0]
        for a in range(n_a):
            out[b, a] = w[first, b, a]
        for k in range(t0 + 1, t1):
            r = idx[k]
            for a in range(n_a):
                out[b, a] += w[r, b, a]
    return out


@kernel
def bank_learn(w, idx, sg_i, action, reached, values_next, alpha, gamma, first, last):
    """One-step Q-learning of macros ``first..last-1``'s own values on ``(s, a, s')``:
    ``Q_m(s, a) += α_m/n [ρ_m + γ_m (1 − ρ_m) max_b Q_m(s', b) − Q_m(s, a)]``, with the
    pseudo-reward ``ρ_m = 1`` where ``m``'s subgoal holds in ``s'`` (then terminal), over the
    ``n`` tilings macro ``m`` reads (``bank_values``). Each current value is the sum of the
    active weights in order from the first."""
    n_a = values_next.shape[1]
    for b in range(first, last):
        t0, t1 = sg_i[SG_TILE_FIRST, b], sg_i[SG_TILE_LAST, b]
        step = alpha / (t1 - t0)
        if reached[b]:
            target = 1.0
        else:
            best = values_next[b, 0]
            for a in range(1, n_a):
                if values_next[b, a] > best:
                    best = values_next[b, a]
            target = gamma * best
        current = 0.0
        for k in range(t0, t1):
            current += w[idx[k], b, action]
        delta = step * (target - current)
        for k in range(t0, t1):
            w[idx[k], b, action] += delta
