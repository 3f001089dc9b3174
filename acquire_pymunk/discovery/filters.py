"""filter-macro: the paper's filter, and ``auto``, the paper's "next step" (automatic filtering).

``paper``: a subgoal is new (no existing macro has it or one within the cluster distance of it) and
there are fewer than ``max_macros`` macros.

``room``: the paper's test, and at most one macro per room (:class:`RoomFilter`).

``auto`` keeps only the macros whose subgoals look like bottlenecks, in two stages:

1. **at proposal, a contrast** (in the spirit of diverse density): a cluster that fills much of the
   world turns up in most trajectories whatever they lead to. So compare the cluster's *support* (the
   fraction of recent reward trajectories that pass through it) with the support a region visited
   as often would have by chance. For a cluster holding a share ``f`` of all observations, a window
   of ``L`` steps (the trajectories' median length) contains it by chance with probability about
   ``1 − (1 − f)^L``. Accept only an excess of at least ``min_excess_support``.
2. **after creation, pruning**: once a macro is ``prune_age`` steps old (its own policy has had
   time to learn, off-policy, from every transition), drop it if, after ``prune_min_executions``
   runs, it reaches its subgoal in less than ``prune_min_success`` of its recent runs (an exponential
   average over about the last ten), or if its main value has beaten the best primitive's in fewer
   than ``prune_min_greedy`` of the states where it was available. A dropped subgoal is not
   proposed again. (Judging the lifetime success rate, as a first version did, dropped every macro
   within 300k steps: they all fail while untrained.)

Each filter is a :class:`MacroFilter` in :data:`FILTERS`, the one registry that the config, the
CLI's ``--filter`` choices and the agent read; a third filter is one :func:`register_filter` call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, Literal, get_args

import numpy as np

from acquire_pymunk.discovery.subgoals import MacroProposal, paper_filter
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.options import INITIATIONS, Initiation

if TYPE_CHECKING:
    from acquire_pymunk.discovery.acquire import AcquireMacrosAgent

__all__ = [
    "FILTERS",
    "MAX_COUNT",
    "MAX_MACROS",
    "MAX_TRAJECTORIES",
    "AutoFilter",
    "DiscoveryConfig",
    "MacroFilter",
    "PaperFilter",
    "RoomFilter",
    "chance_support",
    "excess_support",
    "filter_named",
    "register_filter",
]


class MacroFilter:
    """A filter-macro: which proposed macros to create and, optionally, which to drop later.

    Subclasses set :attr:`name` and override :meth:`accept` (and, to prune, :attr:`prunes` and
    :meth:`prune`). The agent calls :meth:`accept` for every proposal and, every
    ``prune_every`` steps when :attr:`prunes`, :meth:`prune`.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    prunes: ClassVar[bool] = False
    """Whether :meth:`prune` is called (every ``prune_every`` steps)."""
    counts_greedy_wins: ClassVar[bool] = False
    """Whether the agent counts, per macro, the available steps at which its main value beat
    every primitive's (``AcquireMacrosAgent.greedy_wins``; it costs a little every step)."""

    def accept(self, agent: AcquireMacrosAgent, proposal: MacroProposal) -> bool:
        """Whether to create a macro for ``proposal``."""
        raise NotImplementedError

    def prune(self, agent: AcquireMacrosAgent) -> list[tuple[int, str]]:
        """The macros to drop now, as ``(index, reason)``, in increasing index order."""
        return []


class PaperFilter(MacroFilter):
    """The paper's filter-macro: a new subgoal while there are fewer than ``max_macros`` macros."""

    name = "paper"
    description = "the paper's: a new subgoal, away from the existing ones"

    def accept(self, agent: AcquireMacrosAgent, proposal: MacroProposal) -> bool:
        d, clusters = agent.discovery, agent.subgoal_clusters
        existing = [agent.kmeans.centres[c] for c in clusters]
        return paper_filter(
            proposal, existing, clusters.tolist(), d.cluster_threshold, d.max_macros
        )


class RoomFilter(PaperFilter):
    """``room``: the paper's test, and at most one macro per room, the first subgoal found there.

    acQuire proposes many subgoals around one doorway (up to ``max_macros`` in two_rooms, most
    within 2 ft of each other): each takes a share of the exploration and of the choices while
    its own policy learns. With heading-free ``approach`` subgoals every such macro of a room
    reaches the same band of door distance, so one per room keeps what they share.
    """

    name = "room"
    description = "the paper's, and at most one macro per room (the first subgoal found there)"

    def accept(self, agent: AcquireMacrosAgent, proposal: MacroProposal) -> bool:
        if not super().accept(agent, proposal):
            return False
        room = agent.room_of(proposal)
        return all(rec.extra.get("room") != room for rec in agent.macros)


class AutoFilter(PaperFilter):
    """``auto``: the paper's test, then support above chance; later, prune failing macros."""

    name = "auto"
    description = "the paper's next step: support above chance, then pruning"
    prunes = True
    counts_greedy_wins = True

    def accept(self, agent: AcquireMacrosAgent, proposal: MacroProposal) -> bool:
        if not super().accept(agent, proposal) or proposal.cluster in agent.banned_clusters:
            return False
        d = agent.discovery
        lengths = [max(0, len(t) - 2 * d.edge_steps) for t in agent.trajectories.finished]
        return excess_support(proposal, float(np.median(lengths))) >= d.min_excess_support

    def prune(self, agent: AcquireMacrosAgent) -> list[tuple[int, str]]:
        d, drop = agent.discovery, []
        for m, rec in enumerate(agent.macros):
            if agent.t - rec.created_at < d.prune_age:
                continue  # too young to judge: its own values are still being learnt
            fails = (
                rec.executions >= d.prune_min_executions
                and agent.recent_success[m] < d.prune_min_success
            )
            share = agent.greedy_wins[m] / max(1, agent.available_steps[m])
            if fails or share < d.prune_min_greedy:
                rec.extra["greedy_share"] = float(share)
                drop.append(
                    (m, "seldom reaches its subgoal" if fails else "never beats the primitives")
                )
        return drop


FILTERS: dict[str, MacroFilter] = {}
"""Every registered filter-macro, by name."""


def register_filter(f: MacroFilter, *, replace: bool = False) -> MacroFilter:
    """Add ``f`` to :data:`FILTERS` (an existing name needs ``replace=True``)."""
    if not f.name:
        raise ConfigError("filter", f, "a filter needs a name")
    if f.name in FILTERS and not replace:
        raise ConfigError("filter", f.name, "is registered already (pass replace=True)")
    FILTERS[f.name] = f
    return f


def filter_named(name: str) -> MacroFilter:
    """The registered filter called ``name``.

    Raises:
        ConfigError: for a name no filter is registered under.
    """
    try:
        return FILTERS[name]
    except (KeyError, TypeError):
        allowed = ", ".join(repr(k) for k in FILTERS)
        raise ConfigError("filter", name, f"must be one of {allowed}") from None


register_filter(PaperFilter())
register_filter(AutoFilter())
register_filter(RoomFilter())


MAX_MACROS = 200
"""Most macros an agent may create (each costs about 4 MB of value tables once created)."""

MAX_TRAJECTORIES = 1000
"""Most recent trajectories find-common-subsequences may compare."""

MAX_COUNT = 1_000_000_000
"""Upper bound of step counts and periods (they are 64-bit integers in compiled kernels)."""


SubgoalKind = Literal["cluster", "approach", "region", "doorway", "unreachable"]
SUBGOAL_KINDS: tuple[str, ...] = get_args(SubgoalKind)
"""The subgoal kinds of discovered macros (``DiscoveryConfig.subgoal``)."""

CandidateOrder = Literal["support", "nearest"]
CANDIDATE_ORDERS: tuple[str, ...] = get_args(CandidateOrder)
"""The orders in which a peak's candidates meet the filter (``DiscoveryConfig.candidate_order``)."""


@dataclass(frozen=True)
class DiscoveryConfig:
    """Parameters of acQuire-macros (SPEC §7 defaults, but ``subgoal``, ``filter``,
    ``subgoal_initiation``, ``k``, ``candidate_order`` and ``subgoal_radius_scale``: the paper's
    are ``PAPER_DISCOVERY``)."""

    cluster_threshold: float = 5.0
    """Squared Euclidean distance within which an observation joins a cluster."""
    room_weight: float = 10.0
    """Weight of ``room`` in the clustering vector (so no cluster spans two rooms)."""
    k: int = 5
    """Number of recent trajectories find-common-subsequences looks at. SPEC §7 (and the
    paper's preset): 10; the default since round 10 is 5, which creates macros about twice as
    soon (README, round 9)."""
    min_support: float = 0.8
    """Fraction of those trajectories a subgoal cluster must appear in."""
    edge_steps: int = 10
    """Steps at each end of a trajectory whose clusters are left out."""
    peak_threshold: float = 0.0
    """A reward peak must exceed this."""
    max_macros: int = 20
    """No macro is created beyond this many."""
    filter: str = "room"
    """A filter-macro in :data:`FILTERS`: ``paper``, ``auto`` or ``room`` (the default: the
    paper's test and at most one macro per room; the paper's is ``paper``)."""
    min_excess_support: float = 0.3
    """``auto``: support above chance a subgoal needs."""
    prune_every: int = 1000
    """``auto``: steps between pruning checks."""
    prune_min_executions: int = 20
    """``auto``: runs before the success rate is judged."""
    prune_min_success: float = 0.25
    """``auto``: lowest acceptable fraction of runs that reach the subgoal."""
    prune_age: int = 50_000
    """``auto``: steps after creation before the greedy share is judged."""
    prune_min_greedy: float = 0.002
    """``auto``: lowest acceptable share of available states where the macro is the best choice."""
    subgoal: SubgoalKind = "approach"
    """What a discovered macro must reach (``AcquireMacrosAgent._subgoal_of``): its cluster (the
    paper's), or a heading-free band of door distance read from the cluster's centre (``approach``:
    as near the door as the cluster or nearer; ``region``: as near as the cluster, ± the radius);
    ``doorway`` is a diagnostic, the hand-coded doorway macros' subgoal in the cluster's room
    (discovery then chooses only which rooms get a macro, and when); ``unreachable`` is a control
    whose band is empty."""
    candidate_order: CandidateOrder = "nearest"
    """The order in which a peak's candidate subgoals meet the filter: most supported first (the
    paper's ``find-common-subsequences`` order), or ``nearest`` the door first (the default since
    round 10; by the door distance of the cluster's centre). With the ``room`` filter it picks
    which candidate becomes a room's one macro."""
    subgoal_initiation: Initiation = "room"
    """Where a macro with a band subgoal may start: wherever its subgoal does not hold
    (``anywhere``, the paper's rule for every macro), only in its subgoal's room (``room``, the
    default: the hand-coded doorway macros' initiation set), or only outside it (``outside``: a
    macro that takes the robot *into* the room)."""
    subgoal_radius_scale: float = 0.25
    """Radius of a band subgoal in feet of door distance, as a multiple of the cluster radius
    ``√cluster_threshold``: 0.25 since round 10 (a band a quarter as deep, chosen on root seed
    17 and confirmed on 18 and 19, README round 9), 1.0 before."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "filter", filter_named(self.filter).name)
        if self.subgoal not in SUBGOAL_KINDS:
            raise ConfigError("subgoal", self.subgoal, f"must be one of {list(SUBGOAL_KINDS)}")
        if self.candidate_order not in CANDIDATE_ORDERS:
            raise ConfigError(
                "candidate_order", self.candidate_order, f"must be one of {list(CANDIDATE_ORDERS)}"
            )
        if self.subgoal_initiation not in INITIATIONS:
            raise ConfigError(
                "subgoal_initiation",
                self.subgoal_initiation,
                f"must be one of {list(INITIATIONS)}",
            )
        for name in ("cluster_threshold", "room_weight", "subgoal_radius_scale"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not 0 < v < math.inf:
                raise ConfigError(name, v, "must be a positive finite number")
        for name, lo, hi in (
            ("k", 1, MAX_TRAJECTORIES),
            ("max_macros", 1, MAX_MACROS),
            ("prune_every", 1, MAX_COUNT),
            ("prune_min_executions", 1, MAX_COUNT),
            ("prune_age", 1, MAX_COUNT),
            ("edge_steps", 0, MAX_COUNT),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise ConfigError(name, v, f"must be an integer in [{lo}, {hi:,}]")
        for name in ("min_support", "min_excess_support", "prune_min_success", "prune_min_greedy"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not 0 <= v <= 1:
                raise ConfigError(name, v, "must lie in [0, 1]")
        if not isinstance(self.peak_threshold, int | float) or not math.isfinite(
            self.peak_threshold
        ):
            raise ConfigError("peak_threshold", self.peak_threshold, "must be a finite number")


def chance_support(visit_share: float, length: float) -> float:
    """Probability that a window of ``length`` steps meets a region holding ``visit_share`` of visits.

    >>> round(chance_support(0.001, 100), 3), chance_support(0.5, 100) > 0.999
    (0.095, True)
    """
    return 1.0 - (1.0 - visit_share) ** max(length, 0.0)


def excess_support(proposal: MacroProposal, typical_length: float) -> float:
    """Support above chance: how much more often reward trajectories meet the region than chance."""
    return proposal.support - chance_support(proposal.visit_share, typical_length)
