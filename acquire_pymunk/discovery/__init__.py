"""acQuire-macros: adaptive k-means, reward peaks, common subsequences, filters, the agent."""

from acquire_pymunk.discovery.acquire import AcquireMacrosAgent
from acquire_pymunk.discovery.config import PAPER_DISCOVERY, DiscoveryConfig
from acquire_pymunk.discovery.filters import (
    FILTERS,
    AutoFilter,
    AutoFilterConfig,
    MacroFilter,
    chance_support,
    excess_support,
    register_filter,
)
from acquire_pymunk.discovery.inverse import NEAR_DOORWAY, SubgoalMap, SubgoalSummary, near_doorway
from acquire_pymunk.discovery.kmeans import AdaptiveKMeans, clustering_vector_indices
from acquire_pymunk.discovery.peaks import PeakDetector, TrajectoryBuffer
from acquire_pymunk.discovery.subgoals import (
    ClusterSubgoal,
    MacroProposal,
    appearances,
    find_common_subsequences,
    paper_filter,
    propose_new_subgoal_macro,
)

__all__ = [
    "FILTERS",
    "NEAR_DOORWAY",
    "PAPER_DISCOVERY",
    "AcquireMacrosAgent",
    "AdaptiveKMeans",
    "AutoFilter",
    "AutoFilterConfig",
    "ClusterSubgoal",
    "DiscoveryConfig",
    "MacroFilter",
    "MacroProposal",
    "PeakDetector",
    "SubgoalMap",
    "SubgoalSummary",
    "TrajectoryBuffer",
    "appearances",
    "chance_support",
    "clustering_vector_indices",
    "excess_support",
    "find_common_subsequences",
    "near_doorway",
    "paper_filter",
    "propose_new_subgoal_macro",
    "register_filter",
]
