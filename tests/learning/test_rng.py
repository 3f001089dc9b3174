"""The compiled draws from a RandomStream reproduce NumPy's Generator exactly."""

from __future__ import annotations

import numpy as np
import pytest

from acquire_pymunk.learning.kernels import draws
from acquire_pymunk.learning.rng import BLOCK, MARGIN, RandomStream


def _random(s: RandomStream) -> float:
    s.reserve(1)
    return draws.random(s.raw, s.state)


def _integers(s: RandomStream, n: int) -> int:
    s.reserve()  # Lemire's method may reject draws; a step's margin covers them
    return int(draws.integers(s.raw, s.state, n))


@pytest.mark.parametrize("seed", [0, 12345, np.random.SeedSequence(7)], ids=["0", "12345", "ss"])
def test_draws_equal_the_generators(seed):
    ours, numpy = RandomStream(seed), np.random.default_rng(seed)
    plan = np.random.default_rng(1)
    for _ in range(3 * BLOCK):  # across several refills of the buffer
        kind = int(plan.integers(4))
        if kind == 0:
            assert _random(ours) == numpy.random()
        else:  # small ranges (ties, options) and large ones (many rejections tested)
            n = int(plan.integers(1, 40)) if kind < 3 else int(plan.integers(1, 2**32 - 1))
            assert _integers(ours, n) == numpy.integers(n)


def test_reserve_keeps_the_unused_outputs_in_order():
    a, b = RandomStream(3), RandomStream(3)
    for _ in range(BLOCK - 100):
        _random(a)
        _random(b)
    a.reserve()  # 100 left: a refill that keeps them first
    assert a.state[1] - a.state[0] == BLOCK + 100
    assert [_random(a) for _ in range(2 * BLOCK)] == [_random(b) for _ in range(2 * BLOCK)]
    with pytest.raises(ValueError, match="at most"):
        a.reserve(MARGIN + 1)
