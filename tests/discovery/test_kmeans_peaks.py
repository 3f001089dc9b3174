"""Adaptive k-means and check-for-peak, on data whose answer is known."""

from __future__ import annotations

import numpy as np
import pytest

from acquire_pymunk import ConfigError
from acquire_pymunk.discovery import AdaptiveKMeans, PeakDetector, TrajectoryBuffer


def test_threshold_is_inclusive_on_squared_distance():
    km = AdaptiveKMeans(dim=2, threshold=5.0)
    assert km.observe(np.array([0.0, 0.0])) == 0
    assert km.observe(np.array([1.0, 2.0])) == 0  # squared distance exactly 5: joins
    assert km.observe(np.array([10.0, 0.0])) == 1
    # the first centre moved to the mean (0.5, 1.0); (0.5, 1.0) + (2.3, 0) is 5.29 away: new
    assert km.observe(np.array([2.8, 1.0])) == 2


def test_centres_are_running_means():
    km = AdaptiveKMeans(dim=3, threshold=100.0)
    rng = np.random.default_rng(0)
    xs = rng.normal(size=(50, 3))
    for x in xs:
        assert km.observe(x) == 0
    np.testing.assert_allclose(km.centres[0], xs.mean(axis=0), atol=1e-12)
    assert km.counts.tolist() == [50]


def test_nearest_centre_wins_not_the_first():
    km = AdaptiveKMeans(dim=1, threshold=4.0)
    km.observe(np.array([0.0]))
    km.observe(np.array([3.0]))  # 9 > 4 from the first: its own cluster
    assert km.observe(np.array([1.9])) == 1  # 1.21 to the second, 3.61 to the first


def test_query_does_not_change_the_clusters():
    km = AdaptiveKMeans(dim=1, threshold=1.0)
    km.observe(np.array([0.0]))
    assert km.query(np.array([0.5])) == 0
    assert km.query(np.array([5.0])) == -1
    assert km.n == 1 and km.centres[0, 0] == 0.0 and km.counts[0] == 1


def test_growth_into_thousands_keeps_every_centre():
    km = AdaptiveKMeans(dim=2, threshold=0.01, capacity=4)
    grid = np.array([(i, j) for i in range(60) for j in range(60)], dtype=float)
    ids = [km.observe(p) for p in grid]
    assert ids == list(range(3600)) and km.n == 3600
    np.testing.assert_array_equal(km.centres, grid)
    assert [km.observe(p) for p in grid[::97]] == list(range(0, 3600, 97))  # found again


def test_same_inputs_same_clusters():
    rng = np.random.default_rng(3)
    xs = rng.uniform(0, 10, size=(2000, 4))
    a, b = AdaptiveKMeans(4, 5.0), AdaptiveKMeans(4, 5.0)
    assert [a.observe(x) for x in xs] == [b.observe(x) for x in xs]
    np.testing.assert_array_equal(a.centres, b.centres)


def test_bad_threshold():
    with pytest.raises(ConfigError, match="threshold"):
        AdaptiveKMeans(2, 0.0)


def test_peaks_are_local_maxima_above_the_threshold():
    d = PeakDetector(threshold=0.5)
    rewards = [0, 0.4, 0, 1, 0, 0, 2, 2, 0, 1, 3, 0]
    flags = [d.push(r) for r in rewards] + [d.push(0)]
    peaks = [i - 1 for i, f in enumerate(flags) if f]
    # 0.4 is below the threshold; the plateau 2, 2 counts once at its start; 1 rises into 3
    assert peaks == [3, 6, 10]


def test_trajectory_buffer_keeps_only_the_last_k():
    buf = TrajectoryBuffer(k=3)
    for n in range(5):
        for c in range(n + 2):
            buf.append(c)
        buf.close()
    assert [t.tolist() for t in buf.finished] == [[0, 1, 2, 3], [0, 1, 2, 3, 4], [0, 1, 2, 3, 4, 5]]
    assert buf.current_length == 0
    buf.append(9)
    buf.close()
    assert buf.finished[-1].tolist() == [9] and buf.current_length == 0


def test_nearest_is_the_first_of_the_exact_smallest_distances():
    km = AdaptiveKMeans(dim=3, threshold=0.5)
    for c in ([0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [1.0, 1.0, 5.0]):
        km.observe(np.array(c))
    j, d2 = km.nearest(np.array([1.0, 1.0, 0.0]))  # equidistant from the first three
    assert (j, d2) == (0, 2.0)
    x = np.array([0.7, 1.2, 4.1])
    assert km.nearest(x) == (3, float(np.square(km.centres[3] - x).sum()))


def test_the_search_hint_never_changes_the_answer():
    """The compiled step starts the search from the last step's cluster; any hint gives the
    full scan's answer: the first of the smallest distances, within the threshold or not."""
    from acquire_pymunk.learning.kernels import clusters as K

    rng = np.random.default_rng(3)
    km = AdaptiveKMeans(dim=8, threshold=5.0, grid_dims=np.array([7, 5, 0, 3]))
    lattice = 3.0 * rng.integers(-1, 2, (3000, 8))  # centres 3 apart: each its own cluster
    for x in lattice:
        km.observe(x)
    dims, inv_cell, head, links, q = km.grid
    halfway = lattice[:300] + 1.5 * np.eye(8)[rng.integers(8, size=300)]  # exact ties
    for x in np.vstack([halfway, rng.normal(0.0, 6.0, (300, 8)), km.centres[:50]]):
        j_full, d_full = km.nearest(x)
        for hint in (-1, 0, int(rng.integers(km.n)), j_full):
            j, d2 = K.grid_nearest(km._centres, x, dims, inv_cell, head, links, q, 5.0, hint)
            if d_full <= 5.0:
                assert (j, d2) == (j_full, d_full), (x, hint)
            else:
                assert d2 > 5.0
