"""A random stream that Python and compiled code can share: NumPy's ``Generator`` draws, exactly.

:class:`RandomStream` buffers raw PCG64 outputs and derives from them the same numbers as
``numpy.random.default_rng(seed).random()`` and ``.integers(0, n)`` (NumPy's conversion to a double,
its 32-bit halves of a 64-bit output, and Lemire's bounded method), so the compiled agent step can
consume the very stream the Python reference path consumes, from the same buffer.

>>> a, b = RandomStream(7), np.random.default_rng(7)
>>> [a.random(), a.integers(13), a.integers(5)] == [b.random(), b.integers(13), b.integers(5)]
True
"""

from __future__ import annotations

import numpy as np

from acquire_pymunk.learning._kernels import TO_DOUBLE

__all__ = ["RandomStream"]

BLOCK = 4096
"""Raw outputs drawn at a time."""
MARGIN = 256
"""Raw outputs kept available before a compiled step (one step uses a handful)."""
# positions in RandomStream.state
POS, END, HAS_HALF, HALF = 0, 1, 2, 3
_MASK32 = 0xFFFFFFFF


class RandomStream:
    """PCG64 seeded like ``numpy.random.default_rng(seed)``, drawn through a shared buffer.

    Args:
        seed: an integer or a ``SeedSequence``.
    """

    def __init__(self, seed: int | np.random.SeedSequence | None = 0) -> None:
        self._bitgen = np.random.PCG64(seed)
        self.raw = np.zeros(BLOCK + MARGIN, dtype=np.uint64)
        self.state = np.zeros(4, dtype=np.int64)
        """``[next position, end of valid outputs, has a buffered half, the half]``."""

    def reserve(self, k: int = MARGIN) -> None:
        """Make sure at least ``k`` raw outputs are buffered (the unused ones are kept, in order).

        The buffer is never reallocated (compiled code holds it), so ``k`` is at most ``MARGIN``.
        """
        if not 0 <= k <= MARGIN:
            raise ValueError(f"can reserve at most {MARGIN} outputs, not {k}")
        s = self.state
        left = int(s[END] - s[POS])
        if left >= k:
            return
        self.raw[:left] = self.raw[s[POS] : s[END]]
        self.raw[left : left + BLOCK] = self._bitgen.random_raw(BLOCK)
        s[POS], s[END] = 0, left + BLOCK

    def _next64(self) -> int:
        self.reserve(1)
        s = self.state
        value = int(self.raw[s[POS]])
        s[POS] += 1
        return value

    def _next32(self) -> int:
        s = self.state
        if s[HAS_HALF]:
            s[HAS_HALF] = 0
            return int(s[HALF])
        value = self._next64()
        s[HAS_HALF], s[HALF] = 1, value >> 32
        return value & _MASK32

    def random(self) -> float:
        """A double in [0, 1): ``Generator.random()``."""
        return (self._next64() >> 11) * TO_DOUBLE

    def integers(self, n: int) -> int:
        """An integer in [0, n): ``Generator.integers(n)`` for ``1 <= n < 2**32``."""
        if n == 1:
            return 0  # NumPy draws nothing for a single value
        m = self._next32() * n
        leftover = m & _MASK32
        if leftover < n:
            threshold = (_MASK32 - (n - 1)) % n
            while leftover < threshold:
                m = self._next32() * n
                leftover = m & _MASK32
        return m >> 32
