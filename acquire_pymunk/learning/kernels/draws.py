"""Random draws in compiled code: NumPy ``Generator.random()`` and ``.integers(n)``, exactly.

They read the raw PCG64 outputs that :class:`~acquire_pymunk.learning.rng.RandomStream` buffers
(``stream.raw``; ``stream.pos`` = next position, end of valid outputs, has a buffered 32-bit
half, the half), and convert them as NumPy does: a 53-bit integer to a double, 32-bit halves of
a 64-bit output, Lemire's bounded method.
"""

from __future__ import annotations

import numpy as np

from acquire_pymunk._compiled import kernel

__all__ = ["TO_DOUBLE", "integers", "random"]

TO_DOUBLE = 1.0 / 9007199254740992.0
"""2⁻⁵³: a 53-bit integer to a float in [0, 1), as NumPy does."""
_M32 = np.uint64(0xFFFFFFFF)
_S32, _S11 = np.uint64(32), np.uint64(11)


@kernel(inline="always")
def _next64(raw, rs):
    v = raw[rs[0]]
    rs[0] += 1
    return v


@kernel
def random(raw, rs):
    """``Generator.random()``."""
    return np.float64(_next64(raw, rs) >> _S11) * TO_DOUBLE


@kernel
def _next32(raw, rs):
    if rs[2]:
        rs[2] = 0
        return np.uint64(rs[3])
    v = _next64(raw, rs)
    rs[2] = 1
    rs[3] = np.int64(v >> _S32)
    return v & _M32


@kernel
def integers(raw, rs, n):
    """``Generator.integers(n)`` for ``1 <= n < 2**32`` (Lemire's method on 32-bit halves)."""
    if n == 1:
        return 0  # NumPy draws nothing for a single value
    un = np.uint64(n)
    m = _next32(raw, rs) * un
    leftover = m & _M32
    if leftover < un:
        threshold = (_M32 - (un - np.uint64(1))) % un
        while leftover < threshold:
            m = _next32(raw, rs) * un
            leftover = m & _M32
    return np.int64(m >> _S32)
