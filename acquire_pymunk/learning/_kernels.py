"""Compiled (numba) versions of the learning stack's hot loops, bit-identical to the NumPy code.

Each kernel performs the same IEEE operations in the same order as the NumPy reference it replaces
(reductions start from the first element and add the rest in sequence, as NumPy's reduce over a
non-contiguous axis does), so results are identical, not just close. The tests compare both paths.

The NumPy path is used where numba is not installed, or when ``ACQUIRE_PYMUNK_KERNELS=numpy``.
"""

from __future__ import annotations

import numpy as np

from acquire_pymunk._compiled import AVAILABLE, default_enabled

__all__ = ["AVAILABLE", "default_enabled"]

if AVAILABLE:
    import numba

    _MIX_A = np.uint64(0xBF58476D1CE4E5B9)
    _MIX_B = np.uint64(0x94D049BB133111EB)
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
                z = (z ^ (z >> _S30)) * _MIX_A
                z = (z ^ (z >> _S27)) * _MIX_B
                z = z ^ (z >> _S31)
                out[i] = np.int64(z % memory[i]) + base[i]
        return out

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
    def bank_learn(w, idx, action, reached, values_next, step, gamma, m):
        """MacroBank.learn for every macro (pseudo-reward 1 and terminal where reached)."""
        n_a = values_next.shape[1]
        for b in range(m):
            if reached[b]:
                target = 1.0
            else:
                best = values_next[b, 0]
                for a in range(1, n_a):
                    if values_next[b, a] > best:
                        best = values_next[b, a]
                target = gamma * best
            current = w[b, idx[0], action]
            for k in range(1, idx.shape[0]):
                current += w[b, idx[k], action]
            delta = step * (target - current)
            for k in range(idx.shape[0]):
                w[b, idx[k], action] += delta
