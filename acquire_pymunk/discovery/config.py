"""``DiscoveryConfig``: the parameters of acQuire-macros (the paper's Table 1), with their checks.

The defaults are the configuration measured best (``docs/results/``); the paper's is
:data:`PAPER_DISCOVERY`. ``docs/design.md`` says why each default is what it is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, get_args

from acquire_pymunk._checks import check_choice, check_integer, check_number
from acquire_pymunk.discovery.filters import filter_named
from acquire_pymunk.discovery.subgoals import subgoal_kinds
from acquire_pymunk.errors import ConfigError

__all__ = [
    "GRAPH_SOURCES",
    "MAX_MACROS",
    "MAX_TRAJECTORIES",
    "PAPER_DISCOVERY",
    "CandidateOrder",
    "DiscoveryConfig",
    "DiscoveryInitiation",
    "ProgressRoom",
    "ProgressToward",
    "SubgoalKind",
    "SubgoalSource",
]

MAX_MACROS = 200
"""Most macros an agent may create (each costs about 4 MB of value tables once created)."""
MAX_TRAJECTORIES = 1000
"""Most recent trajectories find-common-subsequences may compare."""
_MAX_STEPS = 1_000_000_000

SubgoalKind = str
"""A subgoal kind of discovered macros (``DiscoveryConfig.subgoal``): ``cluster`` (the paper's),
``progress`` (a band on the entry the peak trajectories progress along, ``discovery.progress``),
or a band of door distance in ``subgoals.SUBGOAL_BANDS`` (``approach``, ``region``, ``doorway``,
``whole_room``, ``unreachable``, and any registered)."""
CandidateOrder = Literal["support", "nearest"]
"""The orders in which a peak's candidates meet the filter (``DiscoveryConfig.candidate_order``)."""
SubgoalSource = Literal[
    "discovered",
    "random",
    "eigen",
    "eigen-random",
    "betweenness",
    "betweenness-random",
    "louvain",
    "louvain-random",
]
"""Where a proposal's cluster comes from (``DiscoveryConfig.subgoal_source``)."""
GRAPH_SOURCES = tuple(s for s in get_args(SubgoalSource) if s not in ("discovered", "random"))
"""The sources that choose subgoals on the graph of visited clusters (``discovery.graph``)."""
ProgressToward = Literal["next", "exit"]
"""What a ``progress`` direction points to (``DiscoveryConfig.progress_toward``)."""
Clustering = Literal["paper", "sides", "compass"]
"""The clustering vector (``DiscoveryConfig.clustering``)."""
DiscoveryInitiation = Literal["anywhere", "room", "outside", "sensed"]
"""Where a discovered macro may start (``DiscoveryConfig.subgoal_initiation``): the subgoals'
initiation sets less ``rooms``, a hand-built band's set of start rooms that discovery never makes."""

ProgressBand = Literal["cluster", "meet"]
"""Where a ``progress`` band's edge is (``DiscoveryConfig.progress_band``)."""
SubgoalRooms = Literal["own", "any"]
"""Where a ``progress`` subgoal holds (``DiscoveryConfig.subgoal_rooms``)."""
ProgressRoom = Literal["never", "entered"]
"""Whether a ``progress`` subgoal may be a whole room (``DiscoveryConfig.progress_room``)."""


@dataclass(frozen=True)
class DiscoveryConfig:
    """Parameters of acQuire-macros: distances in the clustering vector's units (feet, with the
    room weighted), counts in trajectories and steps."""

    cluster_threshold: float = 5.0
    """Squared Euclidean distance within which an observation joins a cluster."""
    room_weight: float = 10.0
    """Weight of ``room`` in the clustering vector (so no cluster spans two rooms)."""
    k: int = 5
    """Number of recent trajectories find-common-subsequences looks at. The paper: 10; with 5,
    macros are created about twice as soon, and early macros are what make them pay."""
    min_support: float = 0.8
    """Fraction of those trajectories a subgoal cluster must appear in."""
    edge_steps: int = 10
    """Steps at each end of a trajectory whose clusters are left out."""
    peak_threshold: float = 0.0
    """A reward peak must exceed this."""
    max_macros: int = 20
    """No macro is created beyond this many."""
    filter: str = "room"
    """A filter-macro in ``filters.FILTERS``: ``paper`` (the paper's), ``auto`` (its next step:
    support above chance, then pruning, at the thresholds of ``filters.AutoFilterConfig``),
    ``room`` (the paper's test, and at most one macro per room), ``band`` (at most one per room
    and band), or any registered."""
    subgoal: SubgoalKind = "approach"
    """What a discovered macro must reach (``AcquireMacrosAgent._subgoal_of``): its cluster (the
    paper's), or a heading-free band of door distance read from the cluster's centre (``approach``:
    as near the door as the cluster or nearer; ``region``: as near as the cluster, ± the radius);
    ``doorway`` is a diagnostic, the hand-coded doorway macros' subgoal in the cluster's room
    (discovery then chooses only which rooms get a macro, and when); ``whole_room``, a diagnostic,
    holds anywhere in the cluster's room (a macro that takes the robot into a room; it needs
    ``subgoal_initiation = "outside"`` or ``"anywhere"``); ``unreachable`` is a control whose
    band is empty."""
    candidate_order: CandidateOrder = "nearest"
    """The order in which a peak's candidate subgoals meet the filter: most supported first (the
    paper's ``find-common-subsequences`` order), or ``nearest`` the door first (by the door
    distance of the cluster's centre). With the ``room`` filter it picks which candidate becomes
    a room's one macro."""
    subgoal_initiation: DiscoveryInitiation = "room"
    """Where a macro with a band subgoal may start: wherever its subgoal does not hold
    (``anywhere``, the paper's rule for every macro), only in its subgoal's room (``room``: the
    hand-coded doorway macros' initiation set), or only outside it (``outside``: a macro that
    takes the robot *into* the room)."""
    subgoal_radius_scale: float = 0.25
    """Radius of a band subgoal in feet of door distance, as a multiple of the cluster radius
    ``√cluster_threshold`` (the paper's cluster: 1)."""
    subgoal_source: SubgoalSource = "discovered"
    """Where a proposal's cluster comes from: the peak trajectories' common subsequences (the
    paper's), or, a control, ``random``: each proposal's cluster is replaced by one drawn
    uniformly from the clusters visited so far (from a stream of its own), so that macros come
    as many, of the same kind and at the same steps as discovered ones. The field's graph
    methods on the graph of visited clusters (``discovery.graph``), reward-free: ``eigen``
    (eigenoptions' subgoals, the extremes of the Laplacian's first eigenvectors),
    ``betweenness`` (local maxima of betweenness centrality) or ``louvain`` (Louvain skills'
    ends, the entrances between neighbouring communities), up to ``max_macros`` of them,
    chosen at the first peak after 10,000 steps and again each time the step count has doubled
    (the graph grows fastest early), in their own order of rank; ``eigen-random``,
    ``betweenness-random`` and ``louvain-random`` are their controls (as many, at the same
    steps, of visited clusters at random)."""
    clustering: Clustering = "paper"
    """The entries clustered: the sonars, door distance and bearing, and the room (``paper``),
    and with ``sides`` also the distance to each side's doorway (``SensorSpec.door_sides``), so
    that places near different doors of one room fall in different clusters and a ``progress``
    subgoal may be built on any of those distances; ``compass`` clusters only what does not turn
    with the robot, the compass's four ranges (``SensorSpec.compass``), the door distance and the
    room, so that a cluster, and a ``cluster`` subgoal, is a place."""
    progress_toward: ProgressToward = "next"
    """What a ``progress`` direction points to: the places a trajectory visits just after the
    cluster (``next``), or the last place in the cluster's room before the trajectory leaves it
    (``exit``; a trajectory that ends in the room says nothing)."""
    progress_band: ProgressBand = "cluster"
    """Where a ``progress`` band's edge is: at the cluster's value of its entry (``cluster``: "as
    far along as here, or farther"), or at the median value of the places the trajectories move
    on to (``meet``; with ``progress_toward = "exit"``, the places they leave the room from: "as
    far along as where they leave"). The random control keeps its own cluster's value."""
    subgoal_rooms: SubgoalRooms = "own"
    """Where a ``progress`` band holds: in its cluster's room (``own``), or in every room
    (``any``: one macro, and one policy, for the like place of every room, such as "near the
    doorway on this side"; its initiation is ``anywhere`` or ``sensed``, and the ``band``
    filter keeps one macro per entry and direction)."""
    progress_room: ProgressRoom = "never"
    """Whether the room is an entry of progress too: with ``entered``, where at least
    ``min_agreement`` of the trajectories through a cluster came into its room from another
    before reaching it (``progress.room_entry_of``), the room is a direction of
    progress, scored as a step of its whole range; if it is the one chosen, the subgoal is the
    whole room (every other entry drops out), started only outside it. ``never`` (every earlier
    result): a ``progress`` band is of an entry within the room."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "filter", filter_named(self.filter).name)
        if self.subgoal not in subgoal_kinds():
            raise ConfigError("subgoal", self.subgoal, f"must be one of {subgoal_kinds()}")
        check_choice("candidate_order", self.candidate_order, CandidateOrder)
        check_choice("subgoal_source", self.subgoal_source, SubgoalSource)
        check_choice("progress_toward", self.progress_toward, ProgressToward)
        check_choice("clustering", self.clustering, Clustering)
        check_choice("subgoal_initiation", self.subgoal_initiation, DiscoveryInitiation)
        check_choice("subgoal_rooms", self.subgoal_rooms, SubgoalRooms)
        check_choice("progress_band", self.progress_band, ProgressBand)
        check_choice("progress_room", self.progress_room, ProgressRoom)
        if self.progress_room != "never" and (
            self.subgoal != "progress" or self.subgoal_rooms != "own"
        ):
            raise ConfigError(
                "progress_room", self.progress_room,
                "needs subgoal = 'progress' with subgoal_rooms = 'own' (a room's own band), not "
                f"subgoal = {self.subgoal!r}, subgoal_rooms = {self.subgoal_rooms!r}",
            )  # fmt: skip
        if self.subgoal_source in GRAPH_SOURCES and self.subgoal == "progress":
            raise ConfigError(
                "subgoal_source", self.subgoal_source,
                "chooses clusters on a graph, with no trajectories' progress: use a subgoal "
                "other than 'progress'",
            )  # fmt: skip
        if self.subgoal_rooms == "any" and self.subgoal != "progress":
            raise ConfigError(
                "subgoal_rooms", "any", f"needs subgoal = 'progress', not {self.subgoal!r}"
            )
        if self.subgoal_rooms == "any" and self.subgoal_initiation in ("room", "outside"):
            raise ConfigError(
                "subgoal_initiation", self.subgoal_initiation,
                "needs a room: with subgoal_rooms = 'any', use 'anywhere' or 'sensed'",
            )  # fmt: skip
        if self.subgoal == "whole_room" and self.subgoal_initiation == "room":
            raise ConfigError(
                "subgoal_initiation", "room",
                "never lets a macro start: its subgoal 'whole_room' holds everywhere in its room "
                "(use 'outside' or 'anywhere')",
            )  # fmt: skip
        for name in ("cluster_threshold", "room_weight", "subgoal_radius_scale"):
            check_number(name, getattr(self, name), 0.0, low_open=True)
        check_integer("k", self.k, 1, MAX_TRAJECTORIES)
        check_integer("max_macros", self.max_macros, 1, MAX_MACROS)
        check_integer("edge_steps", self.edge_steps, 0, _MAX_STEPS)
        check_number("min_support", self.min_support, 0.0, 1.0)
        check_number("peak_threshold", self.peak_threshold)


PAPER_DISCOVERY: dict[str, Any] = {
    "subgoal": "cluster",
    "subgoal_initiation": "anywhere",
    "filter": "paper",
    "k": 10,
    "candidate_order": "support",
    "subgoal_radius_scale": 1.0,
}
"""The paper's subgoal kind, initiation, filter, trajectories looked at, candidate order and band
radius (``DiscoveryConfig(**PAPER_DISCOVERY)``)."""
