"""Plane geometry of the world: wall segments derived from rooms and doors, and exact queries.

Walls are zero-thickness segments. They are never written in a scenario file: they are the
boundaries of the rooms, merged where two rooms share a wall, with the door openings cut out.

The point–segment distance uses the clamped projection onto the segment (closest point
``b + (a - b)·t``), the same construction Chipmunk uses for its point queries, so that the analytic and
the Pymunk backends agree to the last bit on which side of the radius a distance falls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

__all__ = [
    "Interval",
    "Segment",
    "WallSet",
    "point_segment_distance",
    "ray_segment_distance",
    "subtract_intervals",
    "union_intervals",
]

Orientation = Literal["horizontal", "vertical"]

# Coordinates closer than this are treated as the same wall line (room edges typed by hand).
LINE_TOLERANCE = 1e-9


@dataclass(frozen=True, slots=True)
class Segment:
    """A wall segment from ``(x0, y0)`` to ``(x1, y1)``, in feet."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def length(self) -> float:
        """Length in feet."""
        return math.hypot(self.x1 - self.x0, self.y1 - self.y0)


Interval = tuple[float, float]


def union_intervals(intervals: list[Interval]) -> list[Interval]:
    """Merge overlapping or touching closed intervals.

    >>> union_intervals([(0.0, 10.0), (10.0, 20.0), (25.0, 30.0)])
    [(0.0, 20.0), (25.0, 30.0)]
    """
    merged: list[list[float]] = []
    for lo, hi in sorted(intervals):
        if merged and lo <= merged[-1][1] + LINE_TOLERANCE:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    return [(lo, hi) for lo, hi in merged]


def subtract_intervals(intervals: list[Interval], holes: list[Interval]) -> list[Interval]:
    """Remove the open ``holes`` from closed ``intervals``; drops pieces of zero length.

    >>> subtract_intervals([(0.0, 10.0)], [(3.5, 6.5)])
    [(0.0, 3.5), (6.5, 10.0)]
    """
    pieces = list(intervals)
    for h_lo, h_hi in holes:
        nxt: list[Interval] = []
        for lo, hi in pieces:
            if h_hi <= lo or h_lo >= hi:
                nxt.append((lo, hi))
                continue
            if h_lo > lo:
                nxt.append((lo, h_lo))
            if h_hi < hi:
                nxt.append((h_hi, hi))
        pieces = nxt
    return [(lo, hi) for lo, hi in pieces if hi - lo > LINE_TOLERANCE]


def point_segment_distance(px: float, py: float, seg: Segment) -> float:
    """Euclidean distance from a point to a segment (clamped projection).

    >>> point_segment_distance(5.0, 1.0, Segment(0.0, 0.0, 10.0, 0.0))
    1.0
    >>> point_segment_distance(12.0, 0.0, Segment(0.0, 0.0, 10.0, 0.0))
    2.0
    """
    dx, dy = seg.x0 - seg.x1, seg.y0 - seg.y1
    t = (dx * (px - seg.x1) + dy * (py - seg.y1)) / (dx * dx + dy * dy)
    t = min(max(t, 0.0), 1.0)
    ex, ey = px - (seg.x1 + dx * t), py - (seg.y1 + dy * t)
    return math.sqrt(ex * ex + ey * ey)


def ray_segment_distance(
    px: float, py: float, angle: float, seg: Segment, max_range: float = math.inf
) -> float:
    """Distance along the ray from ``(px, py)`` at ``angle`` (radians) to ``seg``; ``inf`` on a miss.

    A segment parallel to the ray, even one lying on it, is a miss: the reading is then the limit of
    the readings from rays just to either side, and it is what Chipmunk's segment query returns.

    >>> ray_segment_distance(5.0, 5.0, 0.0, Segment(10.0, 0.0, 10.0, 10.0))
    5.0
    """
    dx, dy = math.cos(angle), math.sin(angle)
    ex, ey = seg.x1 - seg.x0, seg.y1 - seg.y0
    denom = dx * ey - dy * ex
    if denom == 0.0:
        return math.inf
    wx, wy = seg.x0 - px, seg.y0 - py
    t = (wx * ey - wy * ex) / denom
    u = (wx * dy - wy * dx) / denom
    if t < 0.0 or t > max_range or u < 0.0 or u > 1.0:
        return math.inf
    return t


class WallSet:
    """The walls of a world as arrays, with vectorised exact queries.

    Args:
        segments: the wall segments.
    """

    def __init__(self, segments: tuple[Segment, ...]) -> None:
        self.segments = segments
        arr = np.array([(s.x0, s.y0, s.x1, s.y1) for s in segments], dtype=np.float64)
        self._ax, self._ay, self._bx, self._by = (arr[:, i].copy() for i in range(4))
        # For the point query: delta = a - b, as in the scalar version.
        self._dx = self._ax - self._bx
        self._dy = self._ay - self._by
        self._len2 = self._dx * self._dx + self._dy * self._dy
        # For ray casts: e = b - a.
        self._ex = -self._dx
        self._ey = -self._dy

    def __len__(self) -> int:
        return len(self.segments)

    @property
    def packed(self) -> np.ndarray:
        """``(9, walls)``: the point query's ``b, d = a − b, |d|²`` (x and y) and the ray casts'
        ``a, e = b − a``, rows ``bx, by, dx, dy, len2, ax, ay, ex, ey`` (the compiled kernels'
        arrays)."""
        return np.array([self._bx, self._by, self._dx, self._dy, self._len2, self._ax,
                         self._ay, self._ex, self._ey])  # fmt: skip

    def distances(self, px: float, py: float) -> np.ndarray:
        """Distance from a point to every wall, in feet."""
        t = (self._dx * (px - self._bx) + self._dy * (py - self._by)) / self._len2
        np.clip(t, 0.0, 1.0, out=t)
        ex = px - (self._bx + self._dx * t)
        ey = py - (self._by + self._dy * t)
        return np.sqrt(ex * ex + ey * ey)

    def overlaps_disk(self, px: float, py: float, radius: float) -> bool:
        """Whether a disk at ``(px, py)`` overlaps a wall: some distance is strictly below ``radius``."""
        return bool(self.distances(px, py).min() < radius)

    def cast(self, px: float, py: float, angles: np.ndarray, max_range: float) -> np.ndarray:
        """Distance to the nearest wall along each ray, capped at ``max_range``.

        Args:
            px: ray origin x, in feet.
            py: ray origin y, in feet.
            angles: world-frame ray angles, in radians, shape ``(k,)``.
            max_range: the cap, in feet.

        Returns:
            Array of shape ``(k,)``.
        """
        dx = np.cos(angles)[:, None]
        dy = np.sin(angles)[:, None]
        wx = (self._ax - px)[None, :]
        wy = (self._ay - py)[None, :]
        denom = dx * self._ey - dy * self._ex
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            t = (wx * self._ey - wy * self._ex) / denom
            u = (wx * dy - wy * dx) / denom
        hit = (denom != 0.0) & (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
        t = np.where(hit, t, math.inf)
        return np.minimum(t.min(axis=1), max_range)


def wall_lines(
    rooms_edges: list[tuple[Orientation, float, Interval]],
    openings: list[tuple[Orientation, float, Interval]],
) -> tuple[Segment, ...]:
    """Merge room edges into wall segments per line and cut the openings out.

    Args:
        rooms_edges: ``(orientation, coordinate, (lo, hi))`` per room edge; a vertical edge lies on
            ``x = coordinate`` and spans ``y ∈ [lo, hi]``.
        openings: door openings in the same form.

    Returns:
        The wall segments, sorted: horizontal lines first, then vertical, each by coordinate.
    """
    lines: dict[tuple[Orientation, float], list[Interval]] = {}
    keys: dict[tuple[Orientation, float], float] = {}
    for orient, coord, span in rooms_edges:
        key = _line_key(orient, coord, keys)
        lines.setdefault(key, []).append(span)
    holes: dict[tuple[Orientation, float], list[Interval]] = {}
    for orient, coord, span in openings:
        key = _line_key(orient, coord, keys)
        holes.setdefault(key, []).append(span)
    out: list[Segment] = []
    for key in sorted(lines):
        orient, _ = key
        coord = keys[key]
        for lo, hi in subtract_intervals(union_intervals(lines[key]), holes.get(key, [])):
            if orient == "horizontal":
                out.append(Segment(lo, coord, hi, coord))
            else:
                out.append(Segment(coord, lo, coord, hi))
    return tuple(out)


def _line_key(
    orient: Orientation, coord: float, keys: dict[tuple[Orientation, float], float]
) -> tuple[Orientation, float]:
    for key, first in keys.items():
        if key[0] == orient and abs(first - coord) <= LINE_TOLERANCE:
            return key
    key = (orient, coord)
    keys[key] = coord
    return key
