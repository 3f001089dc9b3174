"""The learning stack's per-step rules, each written once, compiled by numba.

These functions *are* the implementation: tile coding (``tile_indices``), value sums
(``row_sums``, ``column_sum``, ``bank_values``), the TD updates (``add_to_column``,
``bank_learn``, with the shaping potentials of ``subgoal_potential``), adaptive k-means
(``cluster_update`` over the ``grid_*`` index), the choice (``_choose_action``), the door
controller (``steer``) and whole agent steps (``agent_step``, ``agent_act``). The Python classes
(``TileCoder``, ``ActionValues``, ``MacroBank``, ``AdaptiveKMeans``, the agents) call them. With
``NUMBA_DISABLE_JIT=1`` the same source runs interpreted, for debugging (a test checks it gives
the same run).

The sums add in NumPy's orders, so that the numbers are those the NumPy code of earlier versions
gave (the golden digests in ``tests/learning/golden.json`` pin them): an axis-0 sum adds the rows
in sequence from the first; a 1-D sum is sequential from 0.0 below 8 terms and pairwise over 8
lanes from 8 on (``column_sum``). Random draws come from the agent's
:class:`~acquire_pymunk.learning.rng.RandomStream` buffer.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from acquire_pymunk._compiled import AVAILABLE, default_enabled

__all__ = [
    "AVAILABLE",
    "Clusters",
    "Coding",
    "Settings",
    "Subgoals",
    "Values",
    "Workspace",
    "default_enabled",
]

# Positions in the agent's settings record (set once, at construction) ...
C_NP, C_TIMEOUT, C_OFF_POLICY, C_AUTO, C_EXPLORE, C_INTERRUPT, C_MACRO_VALUES = range(7)
C_INTRA_WEIGHT, C_MACRO_POLICY, C_OBS_BEARING, C_OBS_OMEGA, C_OBS_SPEED, C_OBS_AHEAD = range(7, 13)
C_REPLAY, C_REPLAY_WARM = 13, 14
N_CONFIG_INT = 15
G_STEP, G_MACRO_STEP, G_GAMMA, G_EPSILON, G_THRESHOLD, G_INV_CELL, G_MARGIN = range(7)
G_MACRO_GAMMA, G_TURN_GAIN, G_CRUISE, G_SHAPING, G_SHAPING_FAR, G_ACTION_GAP = range(7, 13)
N_CONFIG_FLOAT = 13
# ... and in its state arrays (``si``, ``sf``: what changes step by step, and the step's events)
I_T, I_ACTION, I_RUNNING, I_AGE, I_NCOL, I_CLUSTER, I_NCLUSTERS, I_FORCE = range(8)
I_END, I_REACHED, I_START = 8, 9, 10
"""Events of the last call: the macro that ended (or -1), whether in its subgoal, the macro
that started (or -1)."""
I_STEER = 11
"""The door controller's action in the current state (``MP_DOOR_CONTROLLER`` only)."""
I_REPLAY_N = 12
"""How many transitions the macros' replay memory has stored (``C_REPLAY`` > 0 only)."""
N_INT = 13
F_RETURN = 0
N_FLOAT = 1
EXPLORE_ALL, EXPLORE_PRIMITIVES = 0, 1
"""``settings.ints[C_EXPLORE]``: what an ε-random choice picks from (``_choose_action``)."""
MV_SMDP, MV_INTRA, MV_BOTH = 0, 1, 2
"""``settings.ints[C_MACRO_VALUES]``: how the macros' main values learn (``agent_step``)."""
IW_GREEDY, IW_PROBABILITY = 0, 1
"""``settings.ints[C_INTRA_WEIGHT]``: how much an intra-option update counts (``agent_step``)."""
MP_LEARNED, MP_DOOR_CONTROLLER = 0, 1
"""``settings.ints[C_MACRO_POLICY]``: a running macro follows its own learnt values, or the
fixed door controller (``steer`` towards ``door_bearing``; rows ``C_OBS_*`` say where its inputs
are in the observation, ``C_OBS_AHEAD`` −1 for none)."""
STEER_FRICTION = 0.9
"""1 − μ: the controller's one-step forecast of the speeds (SPEC §3's friction)."""
STEER_ANGULAR = np.array([0.0, -0.15, -0.10, -0.05, 0.05, 0.10, 0.15])
STEER_ANGULAR_ACTIONS = np.array([0, 7, 8, 9, 10, 11, 12])
"""The angular accelerations and their actions (SPEC §3's action order), "none" first."""
SG_KIND, SG_CLUSTER, SG_ROOM, SG_ROOM_INDEX, SG_VALUE_INDEX, SG_INITIATION = 0, 1, 2, 3, 4, 5
N_SG_INT = 6
SG_LOW, SG_HIGH = 0, 1
N_SG_FLOAT = 2
"""Rows of a macro bank's subgoal tables (``MacroBank.subgoal_codes``: integers, floats)."""
KIND_CLUSTER, KIND_BAND = 0, 1
"""Subgoal kinds the kernel tests (see ``subgoal_status``)."""
INIT_ANYWHERE, INIT_ROOM, INIT_OUTSIDE = 0, 1, 2
"""Where a band macro may start (row ``SG_INITIATION``): wherever its subgoal does not hold,
only inside its room, only outside it."""
MIX_A = np.uint64(0xBF58476D1CE4E5B9)
MIX_B = np.uint64(0x94D049BB133111EB)
"""SplitMix64's finaliser constants: the tilings' hash and the cluster grid's buckets."""
TO_DOUBLE = 1.0 / 9007199254740992.0
"""2⁻⁵³: a 53-bit integer to a float in [0, 1), as NumPy does (here and in ``rng``)."""
GRID_BUCKETS = 4096
"""Hash buckets of the cluster grid (a power of two)."""
MODE_ACT, MODE_CLUSTER = 1, 2
ACT_FEATURES, ACT_VALUES = 4, 8
"""``agent_act``: code the observation into the current features first; recompute the values
before choosing."""


class Settings(NamedTuple):
    """The agent's configuration as the compiled step reads it (set once, at construction)."""

    ints: np.ndarray
    """Rows ``C_*``: primitives, macro timeout, off-policy macros, count greedy wins,
    exploration rule, interruption, how macro values learn, the intra-option weight, the macros'
    policy, the observation entries the door controller reads, the transitions the macros
    replay per step and whether the replay memory fills from the first step (warm start)."""
    floats: np.ndarray
    """Rows ``G_*``: α and α_m per active feature, γ, ε, the cluster threshold, the cluster
    grid's inverse cell size, the interruption margin, the macros' own discount γ_m, the door
    controller's turn gain and cruising speed, the shaping coefficient κ of the macros'
    pseudo-reward and the distance that stands for "outside the subgoal's room"."""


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
    """The macros' own values ``(macros, macro features, primitives)``."""


class Workspace(NamedTuple):
    """One step's features, values and buffers (rewritten every step)."""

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
    potential: np.ndarray
    """``(2, macros)``: every macro's shaping potential Φ_m in ``s``, then in ``s'``
    (``subgoal_potential``; kept from step to step, used only with κ > 0)."""
    replay_idx: np.ndarray
    """The macros' replay memory (``C_REPLAY`` > 0; a ring, kept from step to step):
    ``(memory, 2, macro features)``, the active macro features of ``s`` and of ``s'``..."""
    replay_obs: np.ndarray
    """... ``(memory, observation)``, ``s'`` itself (its subgoal tests are made at replay, so
    that macros created later learn from it too) ..."""
    replay_meta: np.ndarray
    """... and ``(memory, 2)``: the action taken, the cluster of ``s'``."""
    replay_status: np.ndarray
    replay_q: np.ndarray
    """Buffers of a replayed transition: the macros' status in its ``s'`` and their values."""


class Subgoals(NamedTuple):
    """Every macro's subgoal as ``subgoal_status`` tests it (``MacroBank.subgoal_codes``)."""

    ints: np.ndarray
    """``(N_SG_INT, macros)``: rows ``SG_KIND`` … ``SG_INITIATION``."""
    floats: np.ndarray
    """``(N_SG_FLOAT, macros)``: the band's low and high."""


class Clusters(NamedTuple):
    """acQuire's adaptive k-means, its grid index and the filter's counts (placeholders of size
    1 for agents that do not cluster)."""

    centres: np.ndarray
    counts: np.ndarray
    cidx: np.ndarray
    """Observation entries of the clustering vector."""
    cweight: np.ndarray
    """Their weights."""
    vec: np.ndarray
    """The current clustering vector."""
    stats: np.ndarray
    """``(2, macros)``: steps available, steps its value beat every primitive's."""
    grid_dims: np.ndarray
    head: np.ndarray
    links: np.ndarray
    q: np.ndarray
    """The grid index of the centres (``grid_*``)."""


if AVAILABLE:
    import numba

    _S30, _S27, _S31 = np.uint64(30), np.uint64(27), np.uint64(31)

    @numba.njit(cache=True, nogil=True)
    def tile_indices(obs, gather, low, scale, offset, top, stride, exact, memory, base, salt, out):
        """TileCoder.indices: quantise, clip, mixed-radix code, hash where it does not fit."""
        n_t, n_v = gather.shape
        n_obs = obs.shape[0]
        for i in range(n_t):
            code = 0
            for j in range(n_v):
                g = gather[i, j]
                x = obs[g] if g < n_obs else 0.0
                q = np.floor((x - low[i, j]) * scale[i, j] + offset[i, j])
                if q < 0.0:
                    q = 0.0
                if q > top[i, j]:
                    q = top[i, j]
                code += np.int64(q) * stride[i, j]
            if exact[i]:
                out[i] = code + base[i]
            else:
                z = np.uint64(code) ^ salt[i]
                z = (z ^ (z >> _S30)) * MIX_A
                z = (z ^ (z >> _S27)) * MIX_B
                z = z ^ (z >> _S31)
                out[i] = np.int64(z % memory[i]) + base[i]
        return out

    @numba.njit(cache=True, nogil=True)
    def code_observation(obs, c, out):
        """``tile_indices`` with a :class:`Coding`'s tables."""
        return tile_indices(obs, c.ints[0], c.floats[0], c.floats[1], c.floats[2], c.floats[3],
                            c.ints[1], c.tilings[0], c.hashing[0], c.tilings[1], c.hashing[1],
                            out)  # fmt: skip

    @numba.njit(cache=True, nogil=True)
    def row_sums(w, idx, n, out):
        """``w[idx, :n].sum(axis=0)``: the first row, then the others added in order."""
        first = idx[0]
        for j in range(n):
            out[j] = w[first, j]
        for k in range(1, idx.shape[0]):
            r = idx[k]
            for j in range(n):
                out[j] += w[r, j]
        return out

    @numba.njit(cache=True, nogil=True)
    def bank_values(w, idx, m, out):
        """``w[:m, idx, :].sum(axis=1)`` for the macro bank, shape ``(m, primitives)``."""
        n_a = w.shape[2]
        first = idx[0]
        for b in range(m):
            for a in range(n_a):
                out[b, a] = w[b, first, a]
            for k in range(1, idx.shape[0]):
                r = idx[k]
                for a in range(n_a):
                    out[b, a] += w[b, r, a]
        return out

    @numba.njit(cache=True, nogil=True)
    def bank_learn(w, idx, action, reached, values_next, step, gamma, first, last, potential,
                   shaped, gap):  # fmt: skip
        """One-step Q-learning of macros ``first..last-1`` on ``(s, a, s')``: target 1 where the
        subgoal is reached in ``s'`` (terminal), else ``γ max_b Q_m(s', b)``; each current value
        is the sum of the active weights in order from 0. With ``shaped``, potential-based
        shaping (Ng, Harada & Russell 1999) adds ``γ Φ_m(s') − Φ_m(s)`` (``potential`` rows 1
        and 0) to the target; Φ_m is 0 in the subgoal, so the optimal policy is unchanged. With
        ``gap`` β > 0, advantage learning (Baird 1999; Bellemare et al. 2016): the target loses
        ``β (max_c Q_m(s, c) − Q_m(s, a))``, which widens the gap between the greedy action and
        the others and keeps the greedy policy of the optimal values."""
        n_a = values_next.shape[1]
        for b in range(first, last):
            if reached[b]:
                target = 1.0
            else:
                best = values_next[b, 0]
                for a in range(1, n_a):
                    if values_next[b, a] > best:
                        best = values_next[b, a]
                target = gamma * best
            if shaped:
                target += gamma * potential[1, b] - potential[0, b]
            current = 0.0
            for k in range(idx.shape[0]):
                current += w[b, idx[k], action]
            if gap > 0.0:
                best_here = current
                for c in range(n_a):
                    q = 0.0
                    for k in range(idx.shape[0]):
                        q += w[b, idx[k], c]
                    if q > best_here:
                        best_here = q
                target -= gap * (best_here - current)
            delta = step * (target - current)
            for k in range(idx.shape[0]):
                w[b, idx[k], action] += delta

    # ---- the fused agent step ------------------------------------------------------------------
    _M32 = np.uint64(0xFFFFFFFF)
    _S32, _S11 = np.uint64(32), np.uint64(11)

    @numba.njit(cache=True, nogil=True, inline="always")
    def _next64(raw, rs):
        v = raw[rs[0]]
        rs[0] += 1
        return v

    @numba.njit(cache=True, nogil=True)
    def _random(raw, rs):
        """RandomStream.random."""
        return np.float64(_next64(raw, rs) >> _S11) * TO_DOUBLE

    @numba.njit(cache=True, nogil=True)
    def _next32(raw, rs):
        if rs[2]:
            rs[2] = 0
            return np.uint64(rs[3])
        v = _next64(raw, rs)
        rs[2] = 1
        rs[3] = np.int64(v >> _S32)
        return v & _M32

    @numba.njit(cache=True, nogil=True)
    def _integers(raw, rs, n):
        """RandomStream.integers (Lemire's method on 32-bit halves, as NumPy)."""
        if n == 1:
            return 0
        un = np.uint64(n)
        m = _next32(raw, rs) * un
        leftover = m & _M32
        if leftover < un:
            threshold = (_M32 - (un - np.uint64(1))) % un
            while leftover < threshold:
                m = _next32(raw, rs) * un
                leftover = m & _M32
        return np.int64(m >> _S32)

    @numba.njit(cache=True, nogil=True)
    def column_sum(w, rows, col):
        """``Σ_k w[rows[k], col]``: one action's value, added as NumPy adds a 1-D array
        (sequential below 8 terms, pairwise over 8 lanes from 8 on)."""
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

    @numba.njit(cache=True, nogil=True)
    def _row_distance(centres, j, x):
        """``np.square(centres[j] - x).sum()``, added as NumPy does (pairwise, 8 lanes)."""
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

    @numba.njit(cache=True, nogil=True)
    def squared_distances(centres, n, x, out):
        """``np.square(centres[:n] - x).sum(axis=1)``, each row added as NumPy does (the agent
        uses ``_row_distance`` through the grid; this full scan is its tested form)."""
        for j in range(n):
            out[j] = _row_distance(centres, j, x)
        return out

    _GRID_MASK = np.uint64(GRID_BUCKETS - 1)

    @numba.njit(cache=True, nogil=True)
    def _bucket(q):
        """Hash bucket of integer cell coordinates ``q``."""
        z = np.uint64(0x9E3779B97F4A7C15)
        for g in range(q.shape[0]):
            z = (z ^ np.uint64(q[g] + 0x40000000)) * MIX_A
            z = z ^ (z >> _S31)
        return np.int64(z & _GRID_MASK)

    @numba.njit(cache=True, nogil=True)
    def _cell(v, grid_dims, inv_cell, q):
        for g in range(grid_dims.shape[0]):
            q[g] = np.int64(np.floor(v[grid_dims[g]] * inv_cell))
        return q

    @numba.njit(cache=True, nogil=True)
    def _link(j, b, head, links):
        links[0, j] = head[b]
        links[1, j] = -1
        if head[b] >= 0:
            links[1, head[b]] = j
        head[b] = j
        links[2, j] = b

    @numba.njit(cache=True, nogil=True)
    def _unlink(j, head, links):
        p, n = links[1, j], links[0, j]
        if p >= 0:
            links[0, p] = n
        else:
            head[links[2, j]] = n
        if n >= 0:
            links[1, n] = p

    @numba.njit(cache=True, nogil=True)
    def grid_rebuild(centres, n, grid_dims, inv_cell, head, links, q):
        """Index centres ``0..n-1`` in the grid from scratch."""
        head[:] = -1
        for j in range(n):
            _link(j, _bucket(_cell(centres[j], grid_dims, inv_cell, q[0])), head, links)

    @numba.njit(cache=True, nogil=True)
    def grid_nearest(centres, x, grid_dims, inv_cell, head, links, q):
        """The nearest centre among those in ``x``'s grid cell and its neighbours, ``(j, d2)``.

        Cells are ``sqrt(threshold)`` (a little more) wide along the grid's dimensions, so every
        centre within the threshold of ``x`` is in a neighbouring cell; those get NumPy's exact
        distance and the first (lowest-index) smallest wins, as in AdaptiveKMeans.nearest. A
        farther nearest centre does not matter: ``x`` then founds a cluster either way.
        """
        base = _cell(x, grid_dims, inv_cell, q[0])
        probe = q[1]
        n_g = grid_dims.shape[0]
        best_j = -1
        best = np.inf
        combos = 3**n_g
        for c in range(combos):
            r = c
            for g in range(n_g):
                probe[g] = base[g] + (r % 3) - 1
                r //= 3
            j = head[_bucket(probe)]
            while j >= 0:
                d = _row_distance(centres, j, x)
                if d < best or (d == best and j < best_j):
                    best = d
                    best_j = j
                j = links[0, j]
        return best_j, best

    @numba.njit(cache=True, nogil=True)
    def cluster_update(centres, counts, n, x, j_near, d_near, threshold, grid_dims, inv_cell,
                       head, links, q):  # fmt: skip
        """Adaptive k-means' rule for ``x``, whose nearest centre is ``j_near`` at squared
        distance ``d_near``: within ``threshold`` it joins that cluster, whose centre moves to
        the running mean ``c += (x − c) / count``; otherwise ``x`` founds cluster ``n``. Keeps
        the grid index current. Returns ``(cluster, number of clusters)``."""
        if d_near <= threshold:
            counts[j_near] += 1
            cnt = counts[j_near]
            for k in range(x.shape[0]):
                centres[j_near, k] += (x[k] - centres[j_near, k]) / cnt
            b = _bucket(_cell(centres[j_near], grid_dims, inv_cell, q[0]))
            if b != links[2, j_near]:  # the centre moved to another cell
                _unlink(j_near, head, links)
                _link(j_near, b, head, links)
            return j_near, n
        for k in range(x.shape[0]):
            centres[n, k] = x[k]
        counts[n] = 1
        _link(n, _bucket(_cell(x, grid_dims, inv_cell, q[0])), head, links)
        return n, n + 1

    @numba.njit(cache=True, nogil=True)
    def nearest_centre(centres, n, x):
        """The nearest of centres ``0..n-1`` to ``x`` over all of them (the first of the
        smallest), with its squared distance; ``(-1, inf)`` for ``n == 0``."""
        best_j = -1
        best = np.inf
        for j in range(n):
            d = _row_distance(centres, j, x)
            if d < best:
                best = d
                best_j = j
        return best_j, best

    @numba.njit(cache=True, nogil=True)
    def add_to_column(w, rows, col, delta):
        """The TD update of one action: ``w[rows, col] += delta`` (delta = α/n · TD error)."""
        for k in range(rows.shape[0]):
            w[rows[k], col] += delta

    @numba.njit(cache=True, nogil=True)
    def touch_rows(w, touched, column_init, rows, ncol):
        """Give the rows not yet used their columns' initial weights (values start lazily)."""
        for k in range(rows.shape[0]):
            r = rows[k]
            if not touched[r]:
                for j in range(ncol):
                    w[r, j] = column_init[j]
                touched[r] = 1

    @numba.njit(cache=True, nogil=True)
    def subgoal_status(obs, current, sg_i, sg_f, m):
        """Macro ``m``'s status in ``obs``: ``(may start here, subgoal reached)``.

        - ``KIND_CLUSTER``: reached where the observation's cluster ``current`` is the subgoal
          cluster ``sg_i[SG_CLUSTER, m]`` (the paper's subgoal);
        - ``KIND_BAND``: reached where ``low ≤ obs[value index] ≤ high`` and, if a room index is
          given (≥ 0), ``obs[room index] == room`` (the hand-coded doorways, the heading-free
          regions of discovered subgoals, the controls whose band is empty).

        A macro may start wherever its subgoal does not hold (``INIT_ANYWHERE``), and a band
        macro with a room only inside it (``INIT_ROOM``: the hand-coded doorway macros'
        initiation set) or only outside it (``INIT_OUTSIDE``: a macro that enters the room).
        """
        if sg_i[SG_KIND, m] == KIND_CLUSTER:
            reached = sg_i[SG_CLUSTER, m] == current
            return not reached, reached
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
        return not reached, reached

    @numba.njit(cache=True, nogil=True)
    def macro_status(obs, current, sg_i, sg_f, n_m, status):
        """Every macro's status in ``obs`` (``subgoal_status``) into ``status[0]`` (may start)
        and ``status[1]`` (reached)."""
        for m in range(n_m):
            status[0, m], status[1, m] = subgoal_status(obs, current, sg_i, sg_f, m)

    @numba.njit(cache=True, nogil=True)
    def subgoal_potential(obs, sg_i, sg_f, m, kappa, far):
        """Macro ``m``'s shaping potential in ``obs``: ``Φ = −κ d``, with ``d`` how far the
        band's entry lies outside ``[low, high]`` (0 inside; for an empty band, the gap), or
        ``far`` outside the band's room. A cluster subgoal has no such distance: Φ = 0."""
        if sg_i[SG_KIND, m] == KIND_CLUSTER:
            return 0.0
        ri = sg_i[SG_ROOM_INDEX, m]
        if ri >= 0 and obs[ri] != sg_i[SG_ROOM, m]:
            return -kappa * far
        x = obs[sg_i[SG_VALUE_INDEX, m]]
        return -kappa * (max(0.0, x - sg_f[SG_HIGH, m]) + max(0.0, sg_f[SG_LOW, m] - x))

    @numba.njit(cache=True, nogil=True)
    def potentials(obs, sg_i, sg_f, n_m, kf, out):
        """Every macro's ``subgoal_potential`` in ``obs`` into ``out``."""
        for m in range(n_m):
            out[m] = subgoal_potential(obs, sg_i, sg_f, m, kf[G_SHAPING], kf[G_SHAPING_FAR])

    @numba.njit(cache=True, nogil=True)
    def _greedy(values, n, raw, rs, ties):
        """MacroQAgent._greedy: the first maximum, or a random one of several."""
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
        return ties[_integers(raw, rs, k)]

    @numba.njit(cache=True, nogil=True)
    def steer(bearing, omega, v, ahead, turn_gain, cruise_speed):
        """A proportional controller that steers to a target at egocentric ``bearing``
        (radians, positive to the left), given the turn rate ``omega`` and speed ``v``: it turns
        until the target is ahead, then accelerates to ``cruise_speed``, less when the target
        is off to the side, at most 0.1 ft/step when the wall ``ahead`` is nearer than 1.2 ft
        (``ahead`` < 0: no sonar ahead). Returns the primitive action (SPEC §3's order). The
        scripted forager and the door-controller macros (``MP_DOOR_CONTROLLER``) both use it."""
        if abs(bearing) > 2.5 and omega != 0.0:  # behind: keep turning the way we already turn
            bearing = math.copysign(abs(bearing), omega)
        want_omega = min(max(turn_gain * bearing, -0.35), 0.35)
        # the angular acceleration whose next θ̇ comes closest to the one wanted
        k = 0
        best = abs(STEER_FRICTION * omega + STEER_ANGULAR[0] - want_omega)
        for j in range(1, STEER_ANGULAR.shape[0]):
            err = abs(STEER_FRICTION * omega + STEER_ANGULAR[j] - want_omega)
            if err < best:
                k, best = j, err
        # math.pow, not **: the same correctly rounded pow as CPython's float ** 4
        want_v = cruise_speed * math.pow(max(0.0, math.cos(bearing)), 4.0)
        if 0.0 <= ahead < 1.2:
            want_v = min(want_v, 0.1)
        if best > 0.02 or abs(bearing) > 0.6:
            return STEER_ANGULAR_ACTIONS[k]
        dv = want_v - STEER_FRICTION * v
        if dv > 0.025:
            return 4 if dv < 0.075 else (5 if dv < 0.125 else 6)
        if dv < -0.025:
            return 3 if dv > -0.075 else (2 if dv > -0.125 else 1)
        return 0

    @numba.njit(cache=True, nogil=True)
    def door_controller(obs, settings):
        """``steer`` towards the doorway, from the observation entries ``settings`` names."""
        ki, kf = settings.ints, settings.floats
        ahead = obs[ki[C_OBS_AHEAD]] if ki[C_OBS_AHEAD] >= 0 else -1.0
        return steer(obs[ki[C_OBS_BEARING]], obs[ki[C_OBS_OMEGA]], obs[ki[C_OBS_SPEED]], ahead,
                     kf[G_TURN_GAIN], kf[G_CRUISE])  # fmt: skip

    @numba.njit(cache=True, nogil=True)
    def agent_step(obs, reward, mode, settings, si, sf, raw, rs, values, coding, macro_coding,
                   work, subgoals, clusters):  # fmt: skip
        """One MacroQAgent step (and AcquireMacrosAgent's clustering): steps 1-4 of the
        ``learning.agents`` module docstring, in that order.

        Learns from ``(s, a, reward, s' = obs)``; chooses the next action if ``mode & MODE_ACT``
        (else returns -1 and the caller chooses, with ``agent_act``). Events (a macro ended or
        started) are left in ``si`` for the caller's records. The state comes in records:
        :class:`Settings` (the configuration), ``si``/``sf`` (the state that changes step by
        step and the step's events, ``I_*``/``F_*``), the random stream ``raw``/``rs``,
        then :class:`Values`, the two :class:`Coding` tables, :class:`Workspace`,
        :class:`Subgoals` and :class:`Clusters` (``MacroQAgent._bind_fused`` assembles them).

        How the macros' main values learn (``settings.ints[C_MACRO_VALUES]``):

        - ``MV_SMDP`` (the paper's eq. 1): when the running macro ``m``, started in ``s_t``,
          ends after ``n`` steps, ``Q(s_t, m) += α/n [Σ γⁱ r_{t+1+i} + γⁿ max_b Q(s', b) −
          Q(s_t, m)]``;
        - ``MV_INTRA``: intra-option learning (Sutton, Precup & Singh 1998), on every step and
          for every macro ``m`` that could have started in ``s`` and whose own greedy policy
          takes ``a`` there (``Q_m(s, a) = max_c Q_m(s, c)``), running or not:
          ``Q(s, m) += w α/n [r + γ U(s', m) − Q(s, m)]`` with ``U(s', m) = max_b Q(s', b)``
          where ``m``'s subgoal holds in ``s'`` (it terminates) and ``Q(s', m)`` elsewhere;
          no SMDP update. ``w`` is 1 (``IW_GREEDY``) or the probability that ``m``'s policy,
          breaking ties at random, takes ``a`` (``IW_PROBABILITY``: ``1/k`` for ``k`` tied
          maxima, so that an untrained macro, whose values all tie, does not learn from every
          step as if each action were its own). With the door controller as every macro's
          policy (``MP_DOOR_CONTROLLER``), "its policy takes ``a``" means the controller's
          action in ``s`` (``si[I_STEER]``) is ``a``;
        - ``MV_BOTH``: the intra-option updates, then the SMDP update.
        """
        ki, kf = settings.ints, settings.floats
        w, touched, column_init, bank_w = values
        (phi, phi_m, macro_phi, phi2, phi2_m, q2, qm2, status, options, ties, scratch,
         potential, replay_idx, replay_obs, replay_meta, replay_status, replay_q) = work  # fmt: skip
        sg_i, sg_f = subgoals
        centres, counts, cidx, cweight, vec, stats, grid_dims, grid_head, grid_links, grid_q = (
            clusters
        )
        n_p = ki[C_NP]
        ncol = si[I_NCOL]
        n_m = ncol - n_p
        a = si[I_ACTION]
        gamma = kf[G_GAMMA]
        si[I_T] += 1
        si[I_END] = -1
        si[I_REACHED] = 0
        si[I_START] = -1
        cluster_mode = (mode & MODE_CLUSTER) != 0
        inv_cell = kf[G_INV_CELL]
        j_near = -1
        d_near = np.inf
        current = -1
        if cluster_mode:
            for k in range(cidx.shape[0]):
                vec[k] = obs[cidx[k]] * cweight[k]
            j_near, d_near = grid_nearest(centres, vec, grid_dims, inv_cell, grid_head,
                                          grid_links, grid_q)  # fmt: skip
            # s' is in a cluster's subgoal before the clusters move (a founding vector: none)
            current = j_near if d_near <= kf[G_THRESHOLD] else -1
        if n_m:
            for m in range(n_m):
                status[2, m] = status[0, m]  # could m have started in s
            macro_status(obs, current, sg_i, sg_f, n_m, status)
        available, reached = status[0], status[1]
        code_observation(obs, coding, phi2)
        touch_rows(w, touched, column_init, phi2, ncol)
        row_sums(w, phi2, ncol, q2)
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
        else:
            for j in range(n_p, ncol):
                if q2[j] > best_next:
                    best_next = q2[j]
        # 1. the primitive taken
        touch_rows(w, touched, column_init, phi, ncol)
        current_q = column_sum(w, phi, a)
        add_to_column(w, phi, a, kf[G_STEP] * (reward + gamma * best_next - current_q))
        running = si[I_RUNNING]
        macro_values = ki[C_MACRO_VALUES]
        controlled = ki[C_MACRO_POLICY] == MP_DOOR_CONTROLLER
        if n_m and macro_values != MV_SMDP:  # intra-option: qm2 still holds Q_m(s, ·)
            by_probability = ki[C_INTRA_WEIGHT] == IW_PROBABILITY
            steered = 1.0 if si[I_STEER] == a else 0.0
            for m in range(n_m):
                if not status[2, m]:
                    share = 0.0
                elif controlled:
                    share = steered
                else:
                    share = _policy_share(qm2[m], n_p, a)
                if share > 0.0:
                    weight = share if by_probability else 1.0
                    col = n_p + m
                    u = best_next if reached[m] else q2[col]
                    current_q = column_sum(w, phi, col)
                    delta = kf[G_STEP] * (reward + gamma * u - current_q)
                    add_to_column(w, phi, col, weight * delta)
        if n_m:
            code_observation(obs, macro_coding, phi2_m)
            bank_values(bank_w, phi2_m, n_m, qm2)
            # 2. the macros' own values: all of them, or only the running one
            if ki[C_OFF_POLICY]:
                first, last = 0, n_m
            else:
                first, last = (running, running + 1) if running >= 0 else (0, 0)
            shaped = kf[G_SHAPING] > 0.0
            if shaped:
                potentials(obs, sg_i, sg_f, n_m, kf, potential[1])
            bank_learn(bank_w, phi_m, a, reached, qm2, kf[G_MACRO_STEP], kf[G_MACRO_GAMMA], first,
                       last, potential, shaped, kf[G_ACTION_GAP])  # fmt: skip
            if shaped:
                potential[0, :n_m] = potential[1, :n_m]
            if ki[C_REPLAY] > 0:
                replay_store(phi_m, phi2_m, a, obs, current, si, replay_idx, replay_obs,
                             replay_meta)  # fmt: skip
                replay(bank_w, ki[C_REPLAY], sg_i, sg_f, n_m, first, last, kf, si, raw, rs,
                       replay_idx, replay_obs, replay_meta, replay_status, replay_q,
                       potential)  # fmt: skip
            # 3. the running macro
            if running >= 0:
                m = running
                sf[F_RETURN] += gamma ** np.float64(si[I_AGE]) * reward
                si[I_AGE] += 1
                done = reached[m]
                if _macro_ends(done, si[I_AGE], ki[C_TIMEOUT], ki[C_INTERRUPT], q2[n_p + m],
                               best_next, kf[G_MARGIN]):  # fmt: skip
                    if macro_values != MV_INTRA:
                        col = n_p + m
                        touch_rows(w, touched, column_init, macro_phi, ncol)
                        current_q = column_sum(w, macro_phi, col)
                        target = sf[F_RETURN] + gamma ** np.float64(si[I_AGE]) * best_next
                        add_to_column(w, macro_phi, col, kf[G_STEP] * (target - current_q))
                    si[I_END] = m
                    si[I_REACHED] = 1 if done else 0
                    running = -1
                    si[I_RUNNING] = -1
            phi_m[:] = phi2_m
        elif ki[C_REPLAY_WARM]:  # no macro yet: fill the replay memory for the first ones
            code_observation(obs, macro_coding, phi2_m)
            replay_store(phi_m, phi2_m, a, obs, current, si, replay_idx, replay_obs, replay_meta)
            phi_m[:] = phi2_m
        phi[:] = phi2
        if controlled:
            si[I_STEER] = door_controller(obs, settings)
        if cluster_mode:  # cluster perceptual input (AdaptiveKMeans.observe)
            si[I_CLUSTER], si[I_NCLUSTERS] = cluster_update(
                centres, counts, si[I_NCLUSTERS], vec, j_near, d_near, kf[G_THRESHOLD],
                grid_dims, inv_cell, grid_head, grid_links, grid_q,
            )  # fmt: skip
            if ki[C_AUTO] and n_m:
                for m in range(n_m):
                    if available[m]:
                        stats[0, m] += 1
                        if q2[n_p + m] > best_p:
                            stats[1, m] += 1
        if not (mode & MODE_ACT):
            return -1
        return _choose_action(settings, si, sf, raw, rs, q2, qm2, options, ties, scratch,
                              available, phi,
                              macro_phi, n_p, n_m, running)  # fmt: skip

    @numba.njit(cache=True, nogil=True)
    def replay_store(idx, idx_next, a, obs, current, si, replay_idx, replay_obs, replay_meta):
        """Store ``(s, a, s')`` in the macros' replay ring (``replay_*``), over its oldest."""
        j = si[I_REPLAY_N] % replay_idx.shape[0]
        replay_idx[j, 0, :] = idx
        replay_idx[j, 1, :] = idx_next
        replay_obs[j, :] = obs
        replay_meta[j, 0] = a
        replay_meta[j, 1] = current
        si[I_REPLAY_N] += 1

    @numba.njit(cache=True, nogil=True)
    def replay(bank_w, k, sg_i, sg_f, n_m, first, last, kf, si, raw, rs, replay_idx, replay_obs,
               replay_meta, replay_status, replay_q, potential):  # fmt: skip
        """Experience replay of the macros' own values (Lin 1992): ``k`` transitions drawn
        uniformly from the ring each get ``bank_learn``'s update of macros ``first..last-1``
        again, with their subgoal tests and values in ``s'`` as they are now (``potential`` is
        not read: replay is not shaped)."""
        n = min(si[I_REPLAY_N], replay_idx.shape[0])
        for _ in range(k):
            r = _integers(raw, rs, n)
            macro_status(replay_obs[r], replay_meta[r, 1], sg_i, sg_f, n_m, replay_status)
            bank_values(bank_w, replay_idx[r, 1], n_m, replay_q)
            bank_learn(bank_w, replay_idx[r, 0], replay_meta[r, 0], replay_status[1], replay_q,
                       kf[G_MACRO_STEP], kf[G_MACRO_GAMMA], first, last, potential, False,
                       kf[G_ACTION_GAP])  # fmt: skip

    @numba.njit(cache=True, nogil=True)
    def replay_sweep(bank_w, m, n_m, kf, n_stored, sg_i, sg_f, replay_idx, replay_obs,
                     replay_meta, replay_status, replay_q, potential):  # fmt: skip
        """A new macro ``m``'s warm start: every stored transition, oldest first, gets
        ``bank_learn``'s update of macro ``m`` alone, with ``m``'s subgoal tested in its
        ``s'``."""
        memory = replay_idx.shape[0]
        n = min(n_stored, memory)
        start = (n_stored - n) % memory  # the oldest stored
        for i in range(n):
            r = (start + i) % memory
            replay_status[1, m] = subgoal_status(replay_obs[r], replay_meta[r, 1], sg_i, sg_f,
                                                 m)[1]  # fmt: skip
            bank_values(bank_w, replay_idx[r, 1], n_m, replay_q)
            bank_learn(bank_w, replay_idx[r, 0], replay_meta[r, 0], replay_status[1], replay_q,
                       kf[G_MACRO_STEP], kf[G_MACRO_GAMMA], m, m + 1, potential, False,
                       kf[G_ACTION_GAP])  # fmt: skip

    @numba.njit(cache=True, nogil=True)
    def _policy_share(values, n, a):
        """The probability that the greedy choice over ``values[:n]`` (ties at random) is
        ``a``: 0 where another value is higher, else 1 / (number of tied maxima)."""
        va = values[a]
        ties = 0
        for b in range(n):
            if values[b] > va:
                return 0.0
            if values[b] == va:
                ties += 1
        return 1.0 / ties

    @numba.njit(cache=True, nogil=True)
    def _macro_ends(reached, age, timeout, interrupt, q_macro, best_next, margin):
        """The termination rule of a running macro, after ``age`` steps, in ``s'``: it ends in
        its subgoal or at the timeout; with interruption (Sutton, Singh, Precup & Ravindran
        1998) also where another choice is worth more than continuing by more than ``margin``:
        ``max_b Q(s', b) > Q(s', m) + margin``."""
        if reached or age >= timeout:
            return True
        return interrupt != 0 and best_next > q_macro + margin

    @numba.njit(cache=True, nogil=True)
    def _choose_action(
        settings, si, sf, raw, rs, q2, qm2, options, ties, scratch, available, phi, macro_phi,
        n_p, n_m, running,
    ):  # fmt: skip
        """4. The next primitive action: the running macro's greedy one (or the door
        controller's, ``si[I_STEER]``), else ε-greedy over the primitives and the available
        macros (ties at random); a macro chosen starts now. The ε-random pick is over the same
        options (``EXPLORE_ALL``, the paper's) or over the primitives only
        (``EXPLORE_PRIMITIVES``)."""
        controlled = settings.ints[C_MACRO_POLICY] == MP_DOOR_CONTROLLER
        if running >= 0:
            action = si[I_STEER] if controlled else _greedy(qm2[running], n_p, raw, rs, ties)
        else:
            n_o = 0
            for j in range(n_p):
                options[n_o] = j
                n_o += 1
            for m in range(n_m):
                if available[m]:
                    options[n_o] = n_p + m
                    n_o += 1
            if si[I_FORCE] >= 0:  # a scripted choice (MacroQAgent.force_choices): no draw
                col = si[I_FORCE]
                si[I_FORCE] = -1
            elif _random(raw, rs) < settings.floats[G_EPSILON]:
                n_pick = n_p if settings.ints[C_EXPLORE] == EXPLORE_PRIMITIVES else n_o
                col = options[_integers(raw, rs, n_pick)]
            else:
                for k in range(n_o):
                    scratch[k] = q2[options[k]]
                col = options[_greedy(scratch, n_o, raw, rs, ties)]
            if col < n_p:
                action = col
            else:
                m = col - n_p
                si[I_RUNNING] = m
                macro_phi[:] = phi
                sf[F_RETURN] = 0.0
                si[I_AGE] = 0
                si[I_START] = m
                action = si[I_STEER] if controlled else _greedy(qm2[m], n_p, raw, rs, ties)
        si[I_ACTION] = action
        return action

    @numba.njit(cache=True, nogil=True)
    def agent_act(obs, mode, settings, si, sf, raw, rs, values, coding, macro_coding, work,
                  subgoals, clusters):  # fmt: skip
        """Choose the next action outside a learning step: the first one (``ACT_FEATURES |
        ACT_VALUES``), or after discovery changed the macros (``ACT_VALUES``). Without
        ``ACT_VALUES`` it chooses from the values and the macros' status ``agent_step`` left;
        with it, both are recomputed in ``obs`` (a cluster subgoal compares with
        ``si[I_CLUSTER]``, the cluster after this step's k-means update). Same arguments as
        ``agent_step`` (without the reward)."""
        ki = settings.ints
        w, touched, column_init, bank_w = values
        phi, phi_m, q2, qm2, status = work.phi, work.phi_m, work.q2, work.qm2, work.status
        n_p = ki[C_NP]
        ncol = si[I_NCOL]
        n_m = ncol - n_p
        si[I_START] = -1
        if mode & ACT_FEATURES:
            # both codings, with or without macros: agent_step updates phi_m only while there
            # are macros, so a first macro created later starts from these (kept as it was)
            code_observation(obs, coding, phi)
            code_observation(obs, macro_coding, phi_m)
        if ki[C_MACRO_POLICY] == MP_DOOR_CONTROLLER:
            si[I_STEER] = door_controller(obs, settings)
        if mode & ACT_VALUES:
            touch_rows(w, touched, column_init, phi, ncol)
            row_sums(w, phi, ncol, q2)
            if n_m:
                bank_values(bank_w, phi_m, n_m, qm2)
                macro_status(obs, si[I_CLUSTER], subgoals.ints, subgoals.floats, n_m, status)
                if settings.floats[G_SHAPING] > 0.0:
                    potentials(obs, subgoals.ints, subgoals.floats, n_m, settings.floats,
                               work.potential[0])  # fmt: skip
        return _choose_action(settings, si, sf, raw, rs, q2, qm2, work.options, work.ties,
                              work.choice,
                              status[0], phi, work.macro_phi, n_p, n_m, si[I_RUNNING])  # fmt: skip

    # ---- the Python boundary ---------------------------------------------------------------
    # numba's dispatcher types array arguments in C but tuple arguments in Python, which cost
    # the primitive agent 30 % of its speed with the records passed whole; so Python passes
    # the records' arrays one by one (``flat_records``) and these two rebuild them (free).
    @numba.njit(cache=True, nogil=True)
    def step_flat(
        obs, reward, mode, k_ints, k_floats, si, sf, raw, rs,
        w, touched, column_init, bank_w,
        c_floats, c_ints, c_tilings, c_hashing, m_floats, m_ints, m_tilings, m_hashing,
        phi, phi_m, macro_phi, phi2, phi2_m, q2, qm2, status, options, ties, choice, potential,
        replay_idx, replay_obs, replay_meta, replay_status, replay_q,
        g_ints, g_floats,
        centres, counts, cidx, cweight, vec, stats, grid_dims, head, links, q,
    ):  # fmt: skip
        """``agent_step`` with the records' arrays one by one, in ``flat_records`` order."""
        return agent_step(
            obs, reward, mode, Settings(k_ints, k_floats), si, sf, raw, rs,
            Values(w, touched, column_init, bank_w),
            Coding(c_floats, c_ints, c_tilings, c_hashing),
            Coding(m_floats, m_ints, m_tilings, m_hashing),
            Workspace(phi, phi_m, macro_phi, phi2, phi2_m, q2, qm2, status, options, ties, choice,
                      potential, replay_idx, replay_obs, replay_meta, replay_status, replay_q),
            Subgoals(g_ints, g_floats),
            Clusters(centres, counts, cidx, cweight, vec, stats, grid_dims, head, links, q),
        )  # fmt: skip

    @numba.njit(cache=True, nogil=True)
    def act_flat(
        obs, mode, k_ints, k_floats, si, sf, raw, rs,
        w, touched, column_init, bank_w,
        c_floats, c_ints, c_tilings, c_hashing, m_floats, m_ints, m_tilings, m_hashing,
        phi, phi_m, macro_phi, phi2, phi2_m, q2, qm2, status, options, ties, choice, potential,
        replay_idx, replay_obs, replay_meta, replay_status, replay_q,
        g_ints, g_floats,
        centres, counts, cidx, cweight, vec, stats, grid_dims, head, links, q,
    ):  # fmt: skip
        """``agent_act`` with the records' arrays one by one, in ``flat_records`` order."""
        return agent_act(
            obs, mode, Settings(k_ints, k_floats), si, sf, raw, rs,
            Values(w, touched, column_init, bank_w),
            Coding(c_floats, c_ints, c_tilings, c_hashing),
            Coding(m_floats, m_ints, m_tilings, m_hashing),
            Workspace(phi, phi_m, macro_phi, phi2, phi2_m, q2, qm2, status, options, ties, choice,
                      potential, replay_idx, replay_obs, replay_meta, replay_status, replay_q),
            Subgoals(g_ints, g_floats),
            Clusters(centres, counts, cidx, cweight, vec, stats, grid_dims, head, links, q),
        )  # fmt: skip


def flat_records(*parts: object) -> tuple:
    """The arrays of ``parts`` (records and plain arrays), in order: ``step_flat``'s and
    ``act_flat``'s arguments after the observation, reward and mode."""
    return tuple(a for p in parts for a in (p if isinstance(p, tuple) else (p,)))
