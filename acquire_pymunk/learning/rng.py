"""A random stream that Python and compiled code share: NumPy's ``Generator`` draws, exactly.

:class:`RandomStream` buffers raw PCG64 outputs, seeded as ``numpy.random.default_rng(seed)``; the
compiled draws (:mod:`~acquire_pymunk.learning.kernels.draws`) derive from them the numbers that
``Generator.random()`` and ``.integers(0, n)`` give, from the same buffer.

>>> from acquire_pymunk.learning.kernels import draws
>>> a, b = RandomStream(7), np.random.default_rng(7)
>>> a.reserve()
>>> got = [draws.random(a.raw, a.state), draws.integers(a.raw, a.state, 13)]
>>> got == [b.random(), b.integers(13)]
True
"""

from __future__ import annotations

import numpy as np

__all__ = ["BLOCK", "MARGIN", "RandomStream"]

BLOCK = 4096
"""Raw outputs drawn at a time."""
MARGIN = 256
"""Raw outputs kept available before a compiled step (one step uses a handful)."""
_WIDE = (np.random.PCG64, np.random.PCG64DXSM, np.random.SFC64, np.random.Philox)
POS, END = 0, 1
"""Positions in ``RandomStream.state``: the next output, the end of the valid ones (then whether
a 32-bit half is buffered, and the half)."""


class RandomStream:
    """PCG64 seeded like ``numpy.random.default_rng(seed)``, drawn through a shared buffer.

    Args:
        seed: an integer or a ``SeedSequence``; or a bit generator to draw from (the food's
            stream over an environment's ``np_random``: its outputs are then read ahead, a block
            at a time), one with 64-bit outputs (PCG64, PCG64DXSM, SFC64, Philox).

    Raises:
        ConfigError: for a bit generator of 32-bit outputs (MT19937), whose doubles NumPy builds
            otherwise.
    """

    def __init__(
        self, seed: int | np.random.SeedSequence | np.random.BitGenerator | None = 0
    ) -> None:
        self.raw = np.zeros(BLOCK + MARGIN, dtype=np.uint64)
        self.state = np.zeros(4, dtype=np.int64)
        """``[next position, end of valid outputs, has a buffered half, the half]``."""
        if not isinstance(seed, np.random.BitGenerator):
            self._bitgen: np.random.BitGenerator = np.random.PCG64(seed)
            return
        if not isinstance(seed, _WIDE):
            from acquire_pymunk.errors import ConfigError

            raise ConfigError(
                "bit_generator", type(seed).__name__, "must give 64-bit outputs (PCG64, ...)"
            )
        self._bitgen = seed
        state = seed.state
        if state.get("has_uint32"):  # a 32-bit half NumPy has buffered comes first
            self.state[2], self.state[3] = 1, state["uinteger"]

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
