import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from acquire_pymunk.geometry import (
    Segment,
    WallSet,
    point_segment_distance,
    ray_segment_distance,
    subtract_intervals,
    union_intervals,
)

coord = st.floats(-50, 50, allow_nan=False)


def test_union_merges_touching_and_keeps_gaps():
    assert union_intervals([(10.0, 20.0), (0.0, 10.0), (12.0, 15.0), (30.0, 31.0)]) == [
        (0.0, 20.0),
        (30.0, 31.0),
    ]


def test_subtract_cuts_holes_and_drops_empty_pieces():
    assert subtract_intervals([(0.0, 10.0)], [(3.5, 6.5)]) == [(0.0, 3.5), (6.5, 10.0)]
    assert subtract_intervals([(0.0, 10.0)], [(0.0, 10.0)]) == []
    assert subtract_intervals([(0.0, 10.0)], [(-1.0, 2.0), (8.0, 12.0)]) == [(2.0, 8.0)]


def test_point_segment_distance_by_hand():
    seg = Segment(0.0, 0.0, 10.0, 0.0)
    assert point_segment_distance(5.0, 3.0, seg) == 3.0
    assert point_segment_distance(-3.0, 4.0, seg) == 5.0  # nearest point is the end (0, 0)
    assert point_segment_distance(13.0, -4.0, seg) == 5.0


def test_ray_segment_distance_by_hand():
    wall = Segment(10.0, 0.0, 10.0, 10.0)
    assert ray_segment_distance(5.0, 5.0, 0.0, wall) == 5.0
    assert math.isclose(ray_segment_distance(5.0, 5.0, math.pi / 4, wall), 5.0 * math.sqrt(2))
    assert ray_segment_distance(5.0, 5.0, math.pi, wall) == math.inf  # pointing away
    assert ray_segment_distance(5.0, 5.0, 0.0, wall, max_range=4.0) == math.inf
    assert ray_segment_distance(5.0, 5.0, math.pi / 2, wall) == math.inf  # parallel


@given(coord, coord, coord, coord, coord, coord)
def test_point_segment_distance_is_minimum_over_the_segment(px, py, x0, y0, x1, y1):
    if math.hypot(x1 - x0, y1 - y0) < 1e-3:
        return
    seg = Segment(x0, y0, x1, y1)
    d = point_segment_distance(px, py, seg)
    ts = np.linspace(0.0, 1.0, 2001)
    sampled = np.hypot(x0 + ts * (x1 - x0) - px, y0 + ts * (y1 - y0) - py).min()
    assert d <= sampled + 1e-9
    assert d >= sampled - (seg.length / 2000) - 1e-9


@given(coord, coord, st.floats(0, 2 * math.pi), coord, coord, coord, coord)
def test_ray_hit_lies_on_both_ray_and_segment(px, py, angle, x0, y0, x1, y1):
    seg = Segment(x0, y0, x1, y1)
    if seg.length < 1e-3:
        return
    t = ray_segment_distance(px, py, angle, seg)
    if math.isfinite(t):
        hx, hy = px + t * math.cos(angle), py + t * math.sin(angle)
        assert point_segment_distance(hx, hy, seg) < 1e-6 * (1 + t)


@given(coord, coord, st.lists(st.floats(0, 2 * math.pi), min_size=1, max_size=6))
def test_wallset_agrees_with_scalar_queries(px, py, angles):
    segs = (
        Segment(0.0, 0.0, 20.0, 0.0),
        Segment(10.0, 0.0, 10.0, 3.5),
        Segment(10.0, 6.5, 10.0, 10.0),
        Segment(-5.0, 2.0, 3.0, 17.0),
    )
    walls = WallSet(segs)
    np.testing.assert_array_equal(
        walls.distances(px, py), [point_segment_distance(px, py, s) for s in segs]
    )
    cast = walls.cast(px, py, np.array(angles), 30.0)
    for a, d in zip(angles, cast, strict=True):
        want = min([ray_segment_distance(px, py, a, s, 30.0) for s in segs] + [30.0])
        assert math.isclose(d, want, rel_tol=1e-12, abs_tol=1e-12)
