"""RandomStream reproduces NumPy's Generator exactly, in Python and in the compiled kernel."""

from __future__ import annotations

import numpy as np
import pytest

from acquire_pymunk.learning import _kernels
from acquire_pymunk.learning.rng import BLOCK, MARGIN, RandomStream


@pytest.mark.parametrize("seed", [0, 12345, np.random.SeedSequence(7)], ids=["0", "12345", "ss"])
def test_draws_equal_the_generators(seed):
    ours, numpy = RandomStream(seed), np.random.default_rng(seed)
    plan = np.random.default_rng(1)
    for _ in range(3 * BLOCK):  # across several refills of the buffer
        kind = int(plan.integers(4))
        if kind == 0:
            assert ours.random() == numpy.random()
        else:  # small ranges (ties, options) and large ones (many rejections tested)
            n = int(plan.integers(1, 40)) if kind < 3 else int(plan.integers(1, 2**32 - 1))
            assert ours.integers(n) == numpy.integers(n)


def test_reserve_keeps_the_unused_outputs_in_order():
    a, b = RandomStream(3), RandomStream(3)
    for _ in range(BLOCK - 100):
        a.random()
        b.random()
    a.reserve()  # 100 left: a refill that keeps them first
    assert a.state[1] - a.state[0] == BLOCK + 100
    assert [a.random() for _ in range(2 * BLOCK)] == [b.random() for _ in range(2 * BLOCK)]
    with pytest.raises(ValueError, match="at most"):
        a.reserve(MARGIN + 1)


@pytest.mark.skipif(not _kernels.AVAILABLE, reason="numba is not installed")
def test_the_kernel_draws_the_same_numbers_from_the_same_buffer():
    py, nb = RandomStream(9), RandomStream(9)
    plan = np.random.default_rng(2).integers(0, 30, size=2000).tolist()
    for n in plan:
        py.reserve()
        nb.reserve()
        if n == 0:
            assert py.random() == _kernels._random(nb.raw, nb.state)
        else:
            assert py.integers(n) == _kernels._integers(nb.raw, nb.state, n)
    np.testing.assert_array_equal(py.state, nb.state)
