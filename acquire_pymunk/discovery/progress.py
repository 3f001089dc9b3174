"""Progress subgoals: a band read from the peak trajectories, on no sensor named in advance.

The peak trajectories that share a cluster ``g`` pass through it on their way to reward. Along
each, compare the places (clusters) visited just before ``g`` with those just after, within
``g``'s room (a room is a place, not a direction): an entry of the clustering vector on which
at least ``min_agreement`` of them move the same way is a direction of progress; an entry on
which they disagree drops out. The subgoal is "as far along the most consistent entry as ``g``
(with ``progress_band = "meet"``: as the places the trajectories go to), less a tolerance, or
farther": a band open in the direction of progress, kept only if it is a
place the robot is seldom in: the rarer side of its cluster among its room's visits, and at
most ``MAX_COVER`` of them (``room_cover``; a bottleneck, not a room). Which entries may
carry it is read from what the sensors declare (``SensorBlock.turns``), never from a name; if
the data choose ``door_distance`` falling, the band is the ``approach`` band that the default
builds by name.

The room itself may be a direction of progress (``progress_room = "entered"``): where the
trajectories came into ``g``'s room from another on their way through ``g``, the room is what
they agree on, and the region may be the whole room (``Progress.position`` is then the room's).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.scenario import Scenario
from acquire_pymunk.task import observation_layout

if TYPE_CHECKING:
    from acquire_pymunk.discovery.config import DiscoveryConfig

__all__ = [
    "MAX_COVER",
    "Progress",
    "choose_progress",
    "progress_candidates",
    "progress_entries",
    "progress_of",
    "room_cover",
    "room_entry_of",
]

MAX_COVER = 0.5
"""A band that holds in more than this share of its room's visits is no subgoal: the robot is
mostly there already (``room_cover``)."""


@dataclass(frozen=True)
class Progress:
    """The entry (a position in the clustering vector) along which the trajectories progress."""

    position: int
    direction: int
    """−1: the entry falls through the cluster on the way to reward; +1: it rises."""
    agreement: float
    """Share of trajectories moving that way on it (1: all)."""
    step: float
    """Median change across the cluster, as a share of the entry's range."""
    at: float | None = None
    """Where the band's edge is, in the entry's units: ``None``, at the cluster's own value; with
    ``progress_band = "meet"``, at the median of the places the trajectories move on to (toward
    the exit: where they leave the room)."""

    def reversed(self) -> Progress:
        """The same entry, the other way."""
        return Progress(self.position, -self.direction, self.agreement, -self.step, self.at)

    @property
    def way(self) -> str:
        """``down`` or ``up``: the direction in a macro's name."""
        return "down" if self.direction < 0 else "up"

    def band(self, value: float, tolerance: float) -> tuple[float, float]:
        """``(low, high)``: as far along as ``value`` less ``tolerance``, or farther."""
        if self.direction < 0:
            return -math.inf, value + tolerance
        return value - tolerance, math.inf


def _distinct(trajectory: np.ndarray) -> np.ndarray:
    """The trajectory's clusters with runs of the same cluster collapsed (the places passed)."""
    if len(trajectory) == 0:
        return trajectory
    keep = np.r_[True, trajectory[1:] != trajectory[:-1]]
    return trajectory[keep]


def progress_of(
    g: int,
    trajectories: Sequence[np.ndarray],
    raw_centres: np.ndarray,
    ranges: np.ndarray,
    room_position: int,
    eligible: np.ndarray,
    toward: str = "next",
    window: int = 3,
    min_agreement: float = 0.8,
) -> Progress | None:
    """The direction of progress through cluster ``g`` (see the module), or ``None`` if no entry
    has one: fewer than two trajectories pass through ``g`` with places before and after it in
    its room, or no entry moves the same way in ``min_agreement`` of them. The most consistent
    of :func:`progress_candidates`."""
    found = progress_candidates(g, trajectories, raw_centres, ranges, room_position, eligible,
                                toward, window, min_agreement)  # fmt: skip
    return found[0] if found else None


def progress_candidates(
    g: int,
    trajectories: Sequence[np.ndarray],
    raw_centres: np.ndarray,
    ranges: np.ndarray,
    room_position: int,
    eligible: np.ndarray,
    toward: str = "next",
    window: int = 3,
    min_agreement: float = 0.8,
    meet: bool = False,
    room_entry: bool = False,
) -> list[Progress]:
    """Every entry along which the trajectories through ``g`` progress, the most consistent
    first (agreement times the median change as a share of the entry's range; ties in the
    clustering vector's order).

    Args:
        raw_centres: the cluster centres in the observation's units (room as its index).
        ranges: each clustering entry's range (its sensor's declared bounds), for a common scale.
        room_position: where the room is in the clustering vector.
        eligible: the entries a subgoal may be built on.
        window: places before and after ``g`` compared.
        meet: put each band's edge where the trajectories go (``Progress.at``), not at ``g``.
        room_entry: the room is a candidate too (:func:`room_entry_of`), scored as a step of
            its whole range (ties: before the other entries).
    """
    found = _entry_candidates(g, trajectories, raw_centres, ranges, room_position, eligible,
                              toward, window, min_agreement, meet)  # fmt: skip
    if not room_entry:
        return found
    entered = room_entry_of(g, trajectories, raw_centres, room_position, min_agreement)
    if entered is None:
        return found
    return sorted([entered, *found], key=lambda p: -p.agreement * abs(p.step))


def room_entry_of(
    g: int,
    trajectories: Sequence[np.ndarray],
    raw_centres: np.ndarray,
    room_position: int,
    min_agreement: float = 0.8,
) -> Progress | None:
    """The room as a direction of progress through ``g``: of the trajectories that pass ``g``
    with a place before it (two at least), at least ``min_agreement`` were in another room
    before ``g`` (they came into ``g``'s room on their way to reward); else ``None``."""
    passed = entered = 0
    for _, _, came_in in _passes(g, trajectories, raw_centres, room_position):
        passed += 1
        entered += came_in
    if passed < 2 or entered < min_agreement * passed - 1e-9:
        return None
    return Progress(room_position, 1, entered / passed, 1.0)


def _passes(
    g: int, trajectories: Sequence[np.ndarray], raw_centres: np.ndarray, room_position: int
) -> Iterator[tuple[np.ndarray, np.ndarray, bool]]:
    """Per trajectory that passes ``g`` with a place before it: the rooms of the places it
    passes, where among them ``g`` is, and whether it came into ``g``'s room from another
    before ``g``."""
    room = raw_centres[g, room_position]
    for trajectory in trajectories:
        places = _distinct(np.asarray(trajectory))
        hits = np.flatnonzero(places == g)
        if len(hits) and hits[0] > 0:
            rooms = raw_centres[places, room_position]
            yield rooms, hits, bool(np.any(rooms[: hits[0]] != room))


def _entry_candidates(
    g: int,
    trajectories: Sequence[np.ndarray],
    raw_centres: np.ndarray,
    ranges: np.ndarray,
    room_position: int,
    eligible: np.ndarray,
    toward: str,
    window: int,
    min_agreement: float,
    meet: bool,
) -> list[Progress]:
    """:func:`progress_candidates` of the entries within ``g``'s room."""
    room = raw_centres[g, room_position]
    deltas, befores, afters = [], [], []
    for trajectory in trajectories:
        places = _distinct(np.asarray(trajectory))
        hits = np.flatnonzero(places == g)
        if len(hits) == 0:
            continue
        i = int(hits[0])
        before = [
            c for c in places[max(0, i - window) : i] if raw_centres[c, room_position] == room
        ]
        if toward == "exit":  # the last place in the room before the trajectory leaves it
            left = np.flatnonzero(raw_centres[places[i:], room_position] != room)
            after = [int(places[i + left[0] - 1])] if len(left) else []
        else:
            after = [
                c for c in places[i + 1 : i + 1 + window] if raw_centres[c, room_position] == room
            ]
        if before and after:
            befores.append(raw_centres[before].mean(axis=0))
            afters.append(raw_centres[after].mean(axis=0))
            deltas.append(afters[-1] - befores[-1])
    if len(deltas) < 2:
        return []
    steps = np.array(deltas) / ranges
    signs = np.sign(steps)
    agreement = np.abs(signs.sum(axis=0)) / len(steps)
    median = np.median(steps, axis=0)
    score = agreement * np.abs(median)
    score[~eligible | (agreement < min_agreement)] = -1.0
    score[room_position] = -1.0
    order = np.argsort(-score, kind="stable")
    at = np.median(afters, axis=0) if meet else None
    return [
        Progress(int(e), int(np.sign(median[e])), float(agreement[e]), float(median[e]),
                 None if at is None else float(at[e]))
        for e in order
        if score[e] > 0.0
    ]  # fmt: skip


def room_cover(
    progress: Progress,
    g: int,
    raw_centres: np.ndarray,
    counts: np.ndarray,
    room_position: int,
    tolerance: float,
    sensed: float | None = None,
) -> float:
    """The share of the visits to ``g``'s room whose cluster lies in ``g``'s band: a subgoal is a
    place the robot is seldom in (a bottleneck), so a band that most visits already satisfy is
    none (``MAX_COVER``). For a band of every room (``DiscoveryConfig.subgoal_rooms = "any"``),
    ``sensed`` is its entry's "sees nothing" reading, and the share is of the visits to every
    room where the entry reads below it (where the band's macro may start). For the room itself
    (:func:`room_entry_of`) it is the room's share of every visit."""
    n = len(counts)
    centres, counts = raw_centres[:n], np.asarray(counts, dtype=float)
    if progress.position == room_position:  # the whole room: its share of every visit
        inside = centres[:, room_position] == centres[g, room_position]
        share = float(counts[inside].sum() / counts.sum()) if counts.sum() > 0 else 1.0
        return share if progress.direction > 0 else 1.0 - share
    value = centres[:, progress.position]
    if sensed is None:
        counted = centres[:, room_position] == centres[g, room_position]
    else:
        counted = value < sensed
    edge = progress.at if progress.at is not None else float(centres[g, progress.position])
    low, high = progress.band(edge, tolerance)
    inside = counted & (value >= low) & (value <= high)
    total = counts[counted].sum()
    return float(counts[inside].sum() / total) if total > 0 else 1.0


def choose_progress(
    candidates: Sequence[Progress],
    g: int,
    raw_centres: np.ndarray,
    counts: np.ndarray,
    room_position: int,
    tolerance: float,
    sensed: np.ndarray | None = None,
) -> Progress | None:
    """The band a ``progress`` subgoal is built on: the most consistent of ``candidates`` (the
    first), if it is a bottleneck, the rarer side of its cluster among its room's visits and at
    most ``MAX_COVER`` of them (:func:`room_cover`), else none. ``sensed`` (per clustering
    entry), for bands of every room: see :func:`room_cover`."""
    if not candidates:
        return None
    p = candidates[0]
    at = None if sensed is None else float(sensed[p.position])
    cover = room_cover(p, g, raw_centres, counts, room_position, tolerance, at)
    other = room_cover(p.reversed(), g, raw_centres, counts, room_position, tolerance, at)
    return p if cover <= min(MAX_COVER, other) else None


def progress_entries(
    scenario: Scenario, names: tuple[str, ...], cidx: np.ndarray, d: DiscoveryConfig
) -> tuple[np.ndarray, np.ndarray]:
    """The clustering entries' ranges (their declared bounds) and which of them a ``progress``
    subgoal may be built on: those that do not turn with the robot (``SensorBlock.turns``)."""
    if d.subgoal != "progress":
        return np.ones(len(cidx)), np.zeros(len(cidx), dtype=bool)
    layout = observation_layout(scenario)
    if tuple(names) != layout.names:
        raise ConfigError("subgoal", d.subgoal, f"needs the scenario's observation {layout.names}")
    low, high = layout.bounds
    turns = layout.turns[cidx]
    eligible = ~turns
    return np.where(high > low, high - low, 1.0)[cidx], eligible
