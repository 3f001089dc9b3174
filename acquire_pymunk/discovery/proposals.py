"""A proposal's subgoal: what a discovered macro reaches, of the configured kind
(``DiscoveryConfig.subgoal``), read from its cluster's centre and the trajectories through it.

:class:`ProposalSubgoals` is the part of :class:`~acquire_pymunk.discovery.AcquireMacrosAgent`
that turns a :class:`~acquire_pymunk.discovery.subgoals.MacroProposal` into a subgoal: the
paper's cluster, a heading-free band of door distance in the cluster's room
(``subgoals.SUBGOAL_BANDS``), a band along the entry the trajectories progress on
(``progress``), or a whole room entered from outside it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from acquire_pymunk.discovery.subgoals import SUBGOAL_BANDS, ClusterSubgoal, MacroProposal
from acquire_pymunk.learning.subgoals import BandSubgoal

__all__ = ["ProposalSubgoals"]


class ProposalSubgoals:
    """The subgoal of a new macro (a mixin of ``AcquireMacrosAgent``, whose state it reads)."""

    discovery: Any
    config: Any
    kmeans: Any
    trajectories: Any
    names: tuple[str, ...]
    _band: tuple[int, int, int]
    _cidx: np.ndarray
    _cweight: np.ndarray
    _current: list[int]
    _highs: np.ndarray
    _progress: dict
    _room_pos: int

    def room_of(self, proposal: MacroProposal) -> int:
        """The room of a proposal's cluster, read from its centre."""
        pos = self._room_pos
        return round(float(proposal.centre[pos]) / self._cweight[pos])

    def band_of(self, proposal: MacroProposal) -> list[int]:
        """The proposal's room, and for a ``progress`` subgoal the clustering entry its band is
        on and the direction (the ``band`` filter's key)."""
        p = self._progress.get(proposal.cluster)
        room = self.room_of(proposal) if self.discovery.subgoal_rooms == "own" else -1
        return [room] if p is None else [room, p.position, p.direction]

    def _door_distance_of(self, proposal: MacroProposal) -> float:
        """The door distance of a proposal's cluster centre, in feet."""
        door_pos = self._band[0]
        return float(proposal.centre[door_pos]) / self._cweight[door_pos]

    def _subgoal_of(self, proposal: MacroProposal) -> ClusterSubgoal | BandSubgoal:
        """The subgoal of a new macro, of the configured kind (``DiscoveryConfig.subgoal``): the
        proposal's cluster (``cluster``, the paper's), or a heading-free band of door distance in
        the cluster's room (``subgoals.SUBGOAL_BANDS``: e.g. ``approach``, ``door_distance ≤
        d_c + r``: where the cluster lies, whatever the heading, and everywhere nearer the door).

        ``r`` is ``subgoal_radius_scale · √cluster_threshold`` (the cluster's own radius), and
        ``d_c`` and the room are read from the cluster's centre. With ``subgoal_initiation =
        "room"`` a band macro may start only in its room.
        """
        g, kind = proposal.cluster, self.discovery.subgoal
        if kind == "cluster":
            return ClusterSubgoal(g, f"cluster-{g}", self._current)
        _, room_index, door_index = self._band
        d = self.discovery
        r = d.subgoal_radius_scale * float(np.sqrt(d.cluster_threshold))
        if kind == "progress" and self._progress[g].position == self._room_pos:
            return self._room_subgoal(proposal)
        if kind == "progress":
            p = self._progress[g]
            edge = (
                p.at
                if p.at is not None
                else proposal.centre[p.position] / self._cweight[p.position]
            )
            low, high = p.band(float(edge), r)
            entry, own = int(self._cidx[p.position]), d.subgoal_rooms == "own"
            return BandSubgoal(
                f"progress-{self.names[entry]}-{p.way}-{g}", entry, low, high,
                room_index=room_index if own else -1, room=self.room_of(proposal) if own else -1,
                initiation=d.subgoal_initiation, cluster=g, sensed=float(self._highs[entry]),
            )  # fmt: skip
        low, high = SUBGOAL_BANDS[kind].band(
            self._door_distance_of(proposal), r, self.config.doorway_radius
        )
        return BandSubgoal(
            f"{kind}-{g}", door_index, low, high, room_index=room_index,
            room=self.room_of(proposal), initiation=d.subgoal_initiation, cluster=g,
            sensed=float(self._highs[door_index]),
        )  # fmt: skip

    def _room_subgoal(self, proposal: MacroProposal) -> BandSubgoal:
        """The whole room, entered from outside it (inside, it holds already)."""
        room, room_index, g = self.room_of(proposal), self._band[1], proposal.cluster
        return BandSubgoal(
            f"progress-room-enter-{g}", room_index, -math.inf, math.inf,
            room_index=room_index, room=room, initiation="outside", cluster=g,
        )  # fmt: skip
