"""find-common-subsequences, propose-new-subgoal-macro, filter-macro (paper), and the subgoals of
discovered macros: the paper's cluster, and the registered heading-free bands.

Each is a separate function over plain data so it can be tested on constructed trajectories.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.kernels import records as R
from acquire_pymunk.learning.kernels.support import trajectory_support
from acquire_pymunk.learning.subgoals import SubgoalCode, _Compiled

__all__ = [
    "SUBGOAL_BANDS",
    "ClusterSubgoal",
    "MacroProposal",
    "SubgoalBand",
    "appearances",
    "find_common_subsequences",
    "paper_filter",
    "propose_new_subgoal_macro",
    "register_subgoal_band",
    "subgoal_kinds",
]


def find_common_subsequences(
    trajectories: Sequence[np.ndarray],
    k: int = 10,
    min_support: float = 0.8,
    edge_steps: int = 10,
) -> list[int]:
    """Clusters present in at least ``min_support`` of the last ``k`` trajectories.

    Clusters seen within ``edge_steps`` of either end of any of those trajectories are left out:
    they are the neighbourhoods of the rewards themselves, not subgoals on the way to them.
    Nothing is proposed until ``k`` trajectories exist.

    Args:
        trajectories: cluster-id sequences between reward peaks, oldest first.
        k: how many of the most recent trajectories to look at.
        min_support: fraction of those a cluster must appear in.
        edge_steps: steps at each end of a trajectory whose clusters are left out.

    Returns:
        The subgoal clusters, most supported first (ties by cluster id).

    >>> t = [np.array([7, 7, 1, 2, 3, 9, 9]), np.array([8, 2, 4, 5, 8])]
    >>> find_common_subsequences(t, k=2, min_support=1.0, edge_steps=1)
    [2]
    """
    recent = list(trajectories)[-k:]
    if len(recent) < k:
        return []
    support, edges = _support(recent, edge_steps)
    chosen = np.flatnonzero((support > 0) & ~edges & (support >= min_support * k - 1e-9))
    return chosen[np.lexsort((chosen, -support[chosen]))].tolist()


def appearances(trajectories: Sequence[np.ndarray]) -> np.ndarray:
    """How many of ``trajectories`` each cluster id appears in (indexed by id)."""
    return _support(list(trajectories), 0)[0]


def _support(recent: list, edge_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Per cluster id: the trajectories whose middle holds it, and whether it lies at an end."""
    flat = np.concatenate([np.asarray(t, dtype=np.int64) for t in recent] or [np.zeros(0, int)])
    if len(flat) and flat.min() < 0:
        raise ConfigError("trajectories", int(flat.min()), "must be cluster ids, none negative")
    starts = np.cumsum([0, *(len(t) for t in recent)])
    n_ids = int(flat.max()) + 1 if len(flat) else 0
    support, edges = np.zeros(n_ids, dtype=np.int64), np.zeros(n_ids, dtype=np.bool_)
    trajectory_support(flat, starts, edge_steps, support, edges, np.full(n_ids, -1, np.int64))
    return support, edges


@dataclass(frozen=True)
class MacroProposal:
    """A candidate macro: reach cluster ``cluster`` (centre ``centre`` in clustering space)."""

    cluster: int
    centre: np.ndarray
    support: float
    """Fraction of the recent reward trajectories the cluster appeared in."""
    visit_share: float
    """Fraction of all observations so far that fell in the cluster."""
    proposed_at: int


def propose_new_subgoal_macro(
    cluster: int,
    centres: np.ndarray,
    counts: np.ndarray,
    trajectories: Sequence[np.ndarray],
    t: int,
    seen_in: np.ndarray | None = None,
) -> MacroProposal:
    """One candidate macro for a subgoal cluster, with the statistics the filters use
    (``seen_in``: :func:`appearances` of ``trajectories``, when the caller has it)."""
    recent = list(trajectories)
    if seen_in is None:
        seen_in = appearances(recent)
    support = (int(seen_in[cluster]) if cluster < len(seen_in) else 0) / max(1, len(recent))
    total = max(1, int(counts.sum()))
    return MacroProposal(
        cluster=cluster,
        centre=centres[cluster].copy(),
        support=support,
        visit_share=float(counts[cluster]) / total,
        proposed_at=t,
    )


def paper_filter(
    proposal: MacroProposal,
    existing: Sequence[np.ndarray],
    existing_clusters: Sequence[int],
    threshold: float,
    max_macros: int,
) -> bool:
    """The paper's filter-macro: a new subgoal, not within the cluster distance of an existing one,
    while there are fewer than ``max_macros`` macros."""
    if len(existing_clusters) >= max_macros:
        return False
    if proposal.cluster in existing_clusters:
        return False
    for centre in existing:
        diff = centre - proposal.centre
        if float(diff @ diff) <= threshold:
            return False
    return True


@dataclass
class ClusterSubgoal(_Compiled):
    """Reach a cluster of sensory space: the observation's nearest centre is ``cluster`` (the
    paper's subgoal).

    The agent computes the observation's cluster once per step; the compiled step compares it
    with ``cluster``. :attr:`current` (shared with the agent) lets :meth:`reached` and
    :meth:`available` answer outside the step, by the same test.
    """

    cluster: int
    name: str
    current: list[int]
    """A one-element list shared with the agent: the current observation's cluster (-1: none)."""

    def code(self) -> SubgoalCode:
        """The cluster subgoal as the compiled step tests it."""
        return SubgoalCode(R.KIND_CLUSTER, self.cluster)

    def _status(self, obs: np.ndarray, current: int = -1) -> tuple[bool, bool]:
        return super()._status(obs, self.current[0])


@dataclass(frozen=True)
class SubgoalBand:
    """A kind of heading-free subgoal for discovered macros: a band of door distance in the
    cluster's room, from the cluster centre's door distance ``d_c`` and the band radius ``r``
    (``DiscoveryConfig.subgoal`` names one; the paper's ``cluster`` subgoal is not a band)."""

    name: str
    description: str
    band: Callable[[float, float, float], tuple[float, float]]
    """``(d_c, r, doorway_radius) -> (low, high)``; ``low > high`` is a band never reached."""


SUBGOAL_BANDS: dict[str, SubgoalBand] = {}
"""Every registered band kind, by name (``register_subgoal_band`` adds one)."""


def register_subgoal_band(kind: SubgoalBand, *, replace: bool = False) -> SubgoalBand:
    """Add ``kind`` to :data:`SUBGOAL_BANDS` (an existing name needs ``replace=True``)."""
    if kind.name in ("cluster", "progress"):
        raise ConfigError("subgoal", kind.name, "names a subgoal read from a cluster, not a band")
    if kind.name in SUBGOAL_BANDS and not replace:
        raise ConfigError("subgoal", kind.name, "is registered already (pass replace=True)")
    SUBGOAL_BANDS[kind.name] = kind
    return kind


def subgoal_kinds() -> list[str]:
    """The names ``DiscoveryConfig.subgoal`` accepts: ``cluster`` and every band kind."""
    return ["cluster", "progress", *SUBGOAL_BANDS]


register_subgoal_band(SubgoalBand(
    "approach", "as near the door as the cluster or nearer", lambda d, r, _: (-math.inf, d + r)
))  # fmt: skip
register_subgoal_band(SubgoalBand(
    "region", "as near the door as the cluster, ± the radius", lambda d, r, _: (d - r, d + r)
))  # fmt: skip
register_subgoal_band(SubgoalBand(
    "doorway", "DIAGNOSTIC: the hand-coded doorway macros' subgoal in the cluster's room",
    lambda d, r, radius: (-math.inf, radius),
))  # fmt: skip
register_subgoal_band(SubgoalBand(
    "whole_room", "DIAGNOSTIC: anywhere in the cluster's room (a macro started outside it)",
    lambda d, r, _: (-math.inf, math.inf),
))  # fmt: skip
register_subgoal_band(SubgoalBand(
    "unreachable", "CONTROL: an empty band, never reached", lambda d, r, _: (math.inf, -math.inf)
))  # fmt: skip
