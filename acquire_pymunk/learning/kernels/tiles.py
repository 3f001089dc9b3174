"""Tile coding in compiled code: an observation to its active features (``TileCoder.indices``).

Each variable is quantised ``floor((x − low) · scale + offset)`` and clipped to ``[0, top]``; a
tiling's coordinates form a mixed-radix code, which is the feature where every code fits the
tiling's memory and is hashed (SplitMix64's finaliser, salted per tiling) where it does not.
"""

from __future__ import annotations

import numpy as np

from acquire_pymunk._compiled import kernel

__all__ = ["MIX_A", "MIX_B", "code_observation", "tile_indices"]

MIX_A = np.uint64(0xBF58476D1CE4E5B9)
MIX_B = np.uint64(0x94D049BB133111EB)
"""SplitMix64's finaliser constants: the tilings' hash and the cluster grid's buckets."""
_S30, _S27, _S31 = np.uint64(30), np.uint64(27), np.uint64(31)


@kernel
def tile_indices(obs, gather, low, scale, offset, top, stride, exact, memory, base, salt, out):
    """The active feature of every tiling into ``out``: quantise, clip, code, hash if needed."""
    n_t, n_v = gather.shape
    n_obs = obs.shape[0]
    for i in range(n_t):
        code = 0
        for j in range(n_v):
            g = gather[i, j]
            x = obs[g] if g < n_obs else 0.0
            q = np.floor((x - low[i, j]) * scale[i, j] + offset[i, j])
            if not q >= 0.0:  # below the range, or NaN: every index is bounded by construction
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


@kernel
def code_observation(obs, c, out):
    """``tile_indices`` with a :class:`~.records.Coding`'s tables, into ``out``."""
    tile_indices(obs, c.ints[0], c.floats[0], c.floats[1], c.floats[2], c.floats[3],
                        c.ints[1], c.tilings[0], c.hashing[0], c.tilings[1], c.hashing[1],
                        out)  # fmt: skip
