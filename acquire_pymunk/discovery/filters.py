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

The thresholds are the filter's own (:class:`AutoFilterConfig`), not the agent's
configuration: no study varied them. Another set of them is another filter,
``register_filter(AutoFilter(AutoFilterConfig(prune_age=...), name="auto-late"))``.

Each filter is a :class:`MacroFilter` in :data:`FILTERS`, the one registry that the config, the
CLI's ``--filter`` choices and the agent read; another filter is one :func:`register_filter` call.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from acquire_pymunk._checks import check_integer, check_number
from acquire_pymunk.discovery.subgoals import MacroProposal, paper_filter
from acquire_pymunk.errors import ConfigError

if TYPE_CHECKING:
    from acquire_pymunk.discovery.acquire import AcquireMacrosAgent

__all__ = [
    "FILTERS",
    "MAX_COUNT",
    "AutoFilter",
    "AutoFilterConfig",
    "BandFilter",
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
    ``auto.prune_every`` steps when :attr:`prunes`, :meth:`prune`.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    prunes: ClassVar[bool] = False
    """Whether :meth:`prune` is called (every :attr:`prune_every` steps)."""
    prune_every: int = 0
    """Steps between calls of :meth:`prune` (when :attr:`prunes`)."""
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


class BandFilter(PaperFilter):
    """``band``: the paper's test, and at most one macro per room and band: a ``progress``
    subgoal's entry and direction (a room with doorways on two sides may keep a macro for each),
    any other subgoal one per room as with ``room``."""

    name = "band"
    description = "the paper's, and at most one macro per room and band (entry and direction)"

    def accept(self, agent: AcquireMacrosAgent, proposal: MacroProposal) -> bool:
        if not super().accept(agent, proposal):
            return False
        band = agent.band_of(proposal)
        return all(rec.extra.get("band") != band for rec in agent.macros)


class AutoFilter(PaperFilter):
    """``auto``: the paper's test, then support above chance; later, prune failing macros.

    ``params`` are its thresholds; ``name`` registers another set of them under its own name.
    """

    description = "the paper's next step: support above chance, then pruning"
    prunes = True
    counts_greedy_wins = True

    def __init__(self, params: AutoFilterConfig | None = None, name: str = "auto") -> None:
        self.params = AutoFilterConfig() if params is None else params
        self.name = name  # type: ignore[misc]  # an instance's registered name

    @property
    def prune_every(self) -> int:  # type: ignore[override]
        return self.params.prune_every

    def accept(self, agent: AcquireMacrosAgent, proposal: MacroProposal) -> bool:
        if not super().accept(agent, proposal) or proposal.cluster in agent.banned_clusters:
            return False
        edge = agent.discovery.edge_steps
        lengths = [max(0, len(t) - 2 * edge) for t in agent.trajectories.finished]
        need = self.params.min_excess_support
        return excess_support(proposal, float(np.median(lengths))) >= need

    def prune(self, agent: AcquireMacrosAgent) -> list[tuple[int, str]]:
        d, drop = self.params, []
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


MAX_COUNT = 1_000_000_000
"""Upper bound of step counts and periods (they are 64-bit integers in compiled kernels)."""


@dataclass(frozen=True)
class AutoFilterConfig:
    """Thresholds of an ``auto`` filter (:class:`AutoFilter`; the module docstring)."""

    min_excess_support: float = 0.3
    """Support above chance a subgoal needs."""
    prune_every: int = 1000
    """Steps between pruning checks."""
    prune_min_executions: int = 20
    """Runs before the success rate is judged."""
    prune_min_success: float = 0.25
    """Lowest acceptable recent fraction of runs that reach the subgoal."""
    prune_age: int = 50_000
    """Steps after creation before a macro is judged."""
    prune_min_greedy: float = 0.002
    """Lowest acceptable share of available states where the macro is the best choice."""

    def __post_init__(self) -> None:
        for name in ("prune_every", "prune_min_executions", "prune_age"):
            check_integer(name, getattr(self, name), 1, MAX_COUNT)
        for name in ("min_excess_support", "prune_min_success", "prune_min_greedy"):
            check_number(name, getattr(self, name), 0.0, 1.0)


def chance_support(visit_share: float, length: float) -> float:
    """Probability that a window of ``length`` steps meets a region holding ``visit_share`` of visits.

    >>> round(chance_support(0.001, 100), 3), chance_support(0.5, 100) > 0.999
    (0.095, True)
    """
    return 1.0 - (1.0 - visit_share) ** max(length, 0.0)


def excess_support(proposal: MacroProposal, typical_length: float) -> float:
    """Support above chance: how much more often reward trajectories meet the region than chance."""
    return proposal.support - chance_support(proposal.visit_share, typical_length)


register_filter(PaperFilter())
register_filter(AutoFilter())
register_filter(RoomFilter())
register_filter(BandFilter())
