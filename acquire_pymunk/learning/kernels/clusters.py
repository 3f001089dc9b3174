"""Adaptive k-means in compiled code (MacQueen's rule) over a hashed grid of its centres.

The nearest-centre search looks only at the centres in the query's grid cell and its neighbours.
Cells are a little wider than ``sqrt(threshold)`` along the grid's dimensions, so every centre
within the threshold lies in a neighbouring cell; those get NumPy's exact distance, so the
decision is the full scan's (``nearest_centre``; tested), at a cost that follows the local density,
not the number of clusters.
"""

from __future__ import annotations

import numpy as np

from acquire_pymunk._compiled import kernel
from acquire_pymunk.learning.kernels.tiles import MIX_A

__all__ = [
    "GRID_BUCKETS",
    "MAX_GRID_DIMS",
    "cluster_update",
    "grid_nearest",
    "grid_rebuild",
    "nearest_centre",
    "row_distance",
]

GRID_BUCKETS = 4096
"""Hash buckets of the cluster grid (a power of two)."""
_GRID_MASK_I = np.int64(GRID_BUCKETS - 1)
_S31 = np.uint64(31)


@kernel
def row_distance(centres, j, x):
    """``np.square(centres[j] - x).sum()``, added as NumPy does (pairwise over 8 lanes)."""
    dim = x.shape[0]
    if dim < 8:
        res = 0.0
        for k in range(dim):
            d = centres[j, k] - x[k]
            res += d * d
        return res
    d0, d1 = centres[j, 0] - x[0], centres[j, 1] - x[1]
    d2, d3 = centres[j, 2] - x[2], centres[j, 3] - x[3]
    d4, d5 = centres[j, 4] - x[4], centres[j, 5] - x[5]
    d6, d7 = centres[j, 6] - x[6], centres[j, 7] - x[7]
    r0, r1, r2, r3 = d0 * d0, d1 * d1, d2 * d2, d3 * d3
    r4, r5, r6, r7 = d4 * d4, d5 * d5, d6 * d6, d7 * d7
    i = 8
    while i + 8 <= dim:
        e = centres[j, i] - x[i]
        r0 += e * e
        e = centres[j, i + 1] - x[i + 1]
        r1 += e * e
        e = centres[j, i + 2] - x[i + 2]
        r2 += e * e
        e = centres[j, i + 3] - x[i + 3]
        r3 += e * e
        e = centres[j, i + 4] - x[i + 4]
        r4 += e * e
        e = centres[j, i + 5] - x[i + 5]
        r5 += e * e
        e = centres[j, i + 6] - x[i + 6]
        r6 += e * e
        e = centres[j, i + 7] - x[i + 7]
        r7 += e * e
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < dim:
        e = centres[j, i] - x[i]
        res += e * e
        i += 1
    return res


@kernel
def _key(q):
    """Hash key of integer cell coordinates ``q`` (its low bits are the bucket)."""
    z = np.uint64(0x9E3779B97F4A7C15)
    for g in range(q.shape[0]):
        z = (z ^ np.uint64(q[g] + 0x40000000)) * MIX_A
        z = z ^ (z >> _S31)
    return np.int64(z)


@kernel
def _cell(v, grid_dims, inv_cell, q):
    for g in range(grid_dims.shape[0]):
        q[g] = np.int64(np.floor(v[grid_dims[g]] * inv_cell))
    return q


@kernel
def _link(j, key, head, links):
    b = key & _GRID_MASK_I
    links[j, 0] = head[b]
    links[j, 1] = -1
    if head[b] >= 0:
        links[head[b], 1] = j
    head[b] = j
    links[j, 2] = b
    links[j, 3] = key


@kernel
def _unlink(j, head, links):
    p, n = links[j, 1], links[j, 0]
    if p >= 0:
        links[p, 0] = n
    else:
        head[links[j, 2]] = n
    if n >= 0:
        links[n, 1] = p


@kernel
def grid_rebuild(centres, n, grid_dims, inv_cell, head, links, q):
    """Index centres ``0..n-1`` in the grid from scratch."""
    for b in range(head.shape[0]):
        head[b] = -1
    for j in range(n):
        _link(j, _key(_cell(centres[j], grid_dims, inv_cell, q[0])), head, links)


MAX_GRID_DIMS = 4
"""The grid indexes at most this many of the vector's dimensions (``grid_nearest`` nests one
loop per dimension)."""
SAFE = 1.0 - 1e-9
"""Lower bounds on distances are shrunk by this much, so that rounding never makes one exceed
the distance it bounds."""


@kernel(inline="always")
def _side_gaps(x, grid_dims, inv_cell, g):
    """Lower bounds on the squared distance from ``x`` to the cells below and above its own
    along grid dimension ``g`` (infinite for a dimension the grid does not have)."""
    if g >= grid_dims.shape[0]:
        return np.inf, np.inf
    t = x[grid_dims[g]] * inv_cell
    frac = t - np.floor(t)
    below, above = frac / inv_cell, (1.0 - frac) / inv_cell
    return SAFE * below * below, SAFE * above * above


@kernel(inline="always")
def _offset(o):
    """The cell offset of choice ``o`` along a dimension: its own (0), below (1), above (2)."""
    return 0 if o == 0 else (-1 if o == 1 else 1)


@kernel(inline="always")
def _gap(o, below, above):
    """The squared-distance bound that choice ``o`` adds (``_side_gaps``'s pair)."""
    return 0.0 if o == 0 else (below if o == 1 else above)


@kernel(inline="always")
def _scan_cell(centres, x, head, links, cell, best, best_j):
    """The centres of grid cell ``cell`` (skipping others sharing its bucket) against the best
    so far: the nearer, or the lower index at the same distance."""
    key = _key(cell)
    j = head[key & _GRID_MASK_I]
    while j >= 0:
        if links[j, 3] == key:
            d = row_distance(centres, j, x)
            if d < best or (d == best and j < best_j):
                best = d
                best_j = j
        j = links[j, 0]
    return best, best_j


@kernel
def grid_nearest(centres, x, grid_dims, inv_cell, head, links, q, threshold, hint=-1):
    """The nearest centre within ``threshold`` of ``x``, ``(j, d2)``: the first (lowest-index)
    of the smallest, as ``nearest_centre``; with none within it, some farther one or ``(-1,
    inf)`` (``x`` then founds a cluster whatever its nearest centre).

    Every centre within the threshold lies in ``x``'s grid cell or a neighbouring one (up to
    ``MAX_GRID_DIMS`` dimensions, one nested choice each); a cell, or a whole set of cells
    sharing an offset, is skipped when its distance from ``x`` along the grid's dimensions
    already exceeds the best so far or the threshold. ``hint``, an existing centre (or -1), is
    the first best so far: the last step's cluster is usually near, and every cell farther
    than it is skipped; the answer is the same whatever the hint or the order of the cells."""
    n_g = grid_dims.shape[0]
    base, cell = q[0], q[1]
    for g in range(n_g):
        base[g] = np.int64(np.floor(x[grid_dims[g]] * inv_cell))
        cell[g] = base[g]
    best_j = -1
    best = np.inf
    if hint >= 0:
        best_j = hint
        best = row_distance(centres, hint, x)
    lo0, hi0 = _side_gaps(x, grid_dims, inv_cell, 0)
    lo1, hi1 = _side_gaps(x, grid_dims, inv_cell, 1)
    lo2, hi2 = _side_gaps(x, grid_dims, inv_cell, 2)
    lo3, hi3 = _side_gaps(x, grid_dims, inv_cell, 3)
    for o3 in range(3):
        b3 = _gap(o3, lo3, hi3)
        if b3 > threshold or b3 > best:
            continue
        if n_g > 3:
            cell[3] = base[3] + _offset(o3)
        for o2 in range(3):
            b2 = b3 + _gap(o2, lo2, hi2)
            if b2 > threshold or b2 > best:
                continue
            if n_g > 2:
                cell[2] = base[2] + _offset(o2)
            for o1 in range(3):
                b1 = b2 + _gap(o1, lo1, hi1)
                if b1 > threshold or b1 > best:
                    continue
                if n_g > 1:
                    cell[1] = base[1] + _offset(o1)
                for o0 in range(3):
                    b0 = b1 + _gap(o0, lo0, hi0)
                    if b0 > threshold or b0 > best:
                        continue
                    cell[0] = base[0] + _offset(o0)
                    best, best_j = _scan_cell(centres, x, head, links, cell, best, best_j)
    return best_j, best


@kernel
def nearest_centre(centres, n, x):
    """The nearest of centres ``0..n-1`` to ``x`` over all of them (the first of the smallest),
    with its squared distance; ``(-1, inf)`` for ``n == 0``."""
    best_j = -1
    best = np.inf
    for j in range(n):
        d = row_distance(centres, j, x)
        if d < best:
            best = d
            best_j = j
    return best_j, best


@kernel
def cluster_update(centres, counts, n, x, j_near, d_near, threshold, grid_dims, inv_cell, head,
                   links, q):  # fmt: skip
    """MacQueen's rule for ``x``, whose nearest centre is ``j_near`` at squared distance
    ``d_near``: within ``threshold`` it joins that cluster, whose centre moves to the running mean
    ``c += (x − c) / count``; otherwise ``x`` founds cluster ``n``. Keeps the grid index current.
    Returns ``(cluster, number of clusters)``."""
    if d_near <= threshold:
        counts[j_near] += 1
        cnt = counts[j_near]
        for k in range(x.shape[0]):
            centres[j_near, k] += (x[k] - centres[j_near, k]) / cnt
        key = _key(_cell(centres[j_near], grid_dims, inv_cell, q[0]))
        if key != links[j_near, 3]:  # the centre moved to another cell
            _unlink(j_near, head, links)
            _link(j_near, key, head, links)
        return j_near, n
    for k in range(x.shape[0]):
        centres[n, k] = x[k]
    counts[n] = 1
    _link(n, _key(_cell(x, grid_dims, inv_cell, q[0])), head, links)
    return n, n + 1
