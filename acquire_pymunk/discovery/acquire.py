"""``AcquireMacrosAgent``: the paper's Table 1 on top of Macro Q-learning.

Each step, in the paper's order::

    given s_t, select a_t (ε-greedy)        -> returned by the previous step
    transition to s_{t+1}, receive r_t      -> the arguments of step()
    update Q-values using Macro Q-learning  -> kernels.step.agent_step, steps 1-5
    save (s_t, a_t, r_t)                    -> the cluster of s_t joins the current trajectory
    cluster perceptual input                -> adaptive k-means (kernels.clusters.cluster_update)
    if check-for-peak(r):                   -> a reward peak closes the trajectory
        sg = find-common-subsequences(k)
        foreach subgoal g in sg:
            m = propose-new-subgoal-macro(g)
            if filter-macro(m): create-new-macro(m)

Macro Q-learning needs to know, before the clusters move, whether ``s_{t+1}`` lies in a macro's
subgoal: that is a read-only query of the k-means (the same answer the update gives, except that a
vector founding a new cluster is in no subgoal yet).

The learning, the clustering and the choice run as one compiled step; Python takes over only on
the steps that discover or prune macros (known beforehand: peaks depend on the rewards alone).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from acquire_pymunk.discovery.config import GRAPH_SOURCES, DiscoveryConfig
from acquire_pymunk.discovery.filters import MacroFilter, filter_named
from acquire_pymunk.discovery.graph import ClusterGraph, graph_subgoals
from acquire_pymunk.discovery.kmeans import (
    AdaptiveKMeans,
    clustering_variables,
    clustering_vector_indices,
    grid_dimensions,
)
from acquire_pymunk.discovery.peaks import PeakDetector, TrajectoryBuffer
from acquire_pymunk.discovery.progress import (
    Progress,
    choose_progress,
    progress_candidates,
    progress_entries,
)
from acquire_pymunk.discovery.proposals import ProposalSubgoals
from acquire_pymunk.discovery.subgoals import (
    MacroProposal,
    appearances,
    find_common_subsequences,
    propose_new_subgoal_macro,
)
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.agents import MacroQAgent
from acquire_pymunk.learning.config import LearningConfig
from acquire_pymunk.learning.features import SonarRoles
from acquire_pymunk.learning.interface import checked_reward
from acquire_pymunk.learning.kernels import records as K
from acquire_pymunk.learning.options import MacroRecord
from acquire_pymunk.learning.tiles import FeatureSpec
from acquire_pymunk.scenario import Scenario
from acquire_pymunk.task import observation_bounds

__all__ = ["AcquireMacrosAgent"]

_CONTROL_KEY = 0xC0
"""The spawn key of the random-subgoal control's stream (beside the agent's own)."""


def _band_positions(
    names: tuple[str, ...], cidx: np.ndarray, cweight: np.ndarray, d: DiscoveryConfig
) -> tuple[int, int, int]:
    """Where ``door_distance`` is in the clustering vector, and ``room`` and ``door_distance``
    in the observation (band subgoals, and the ``nearest`` candidate order, are read from a
    cluster's centre, its room by ``AcquireMacrosAgent.room_of``)."""
    if d.subgoal in ("cluster", "progress") and d.candidate_order == "support":
        return -1, (names.index("room") if d.subgoal == "progress" else -1), -1
    vector = [names[i] for i in cidx]
    missing = [v for v in ("room", "door_distance") if v not in vector]
    if missing:
        field, value = (
            ("subgoal", d.subgoal) if d.subgoal != "cluster" else ("candidate_order", "nearest")
        )
        raise ConfigError(field, value, f"needs {missing} in the clustering vector {vector}")
    return vector.index("door_distance"), names.index("room"), names.index("door_distance")


class AcquireMacrosAgent(ProposalSubgoals, MacroQAgent):
    """Macro Q-learning that grows subgoal macros online (the paper's Table 1).

    Args:
        scenario: the world.
        names: the observation's entry names.
        n_primitives: number of primitive actions.
        config: learning parameters.
        discovery: acQuire-macros parameters (clustering, peaks, subsequences, filter).
        features: main tile coding.
        macro_features_spec: the macros' own tile coding.
        seed: seeds the agent's generator.
    """

    def __init__(
        self,
        scenario: Scenario,
        names: tuple[str, ...],
        n_primitives: int,
        config: LearningConfig | None = None,
        discovery: DiscoveryConfig | None = None,
        features: FeatureSpec | None = None,
        macro_features_spec: FeatureSpec | None = None,
        seed: int | np.random.SeedSequence = 0,
    ) -> None:
        d = self.discovery = discovery or DiscoveryConfig()
        self.names = names = tuple(names)
        vector = self._derive_clustering()
        grid_dims = grid_dimensions(vector, SonarRoles.of(scenario.sensors))
        self.kmeans = AdaptiveKMeans(len(self._cidx), d.cluster_threshold, grid_dims=grid_dims)
        self.peaks = PeakDetector(d.peak_threshold)
        self.trajectories = TrajectoryBuffer(d.k)
        self._current = [-1]  # cluster of the newest observation, shared with the subgoals
        self.current_cluster = -1
        self._previous_cluster = -1
        self._grid_version = -1
        self.dropped: list[MacroRecord] = []
        self._banned: set[int] = set()
        self._ranges, self._eligible = progress_entries(scenario, names, self._cidx, d)
        self._progress: dict[int, Progress] = {}
        self._highs = observation_bounds(scenario)[1]  # a ``sensed`` band's "sees nothing"
        self.graph = ClusterGraph() if d.subgoal_source in GRAPH_SOURCES else None
        """The graph of visited clusters, for a graph source (``discovery.graph``)."""
        super().__init__(
            scenario, names, n_primitives, config, (), features, macro_features_spec, seed,
            macro_capacity=d.max_macros,
        )  # fmt: skip

    def _derive_clustering(self) -> tuple[str, ...]:
        """The filter, the clustering vector and the positions read from it, from the config
        and the observation's names (a loaded agent derives them again); the vector's names."""
        d, names = self.discovery, self.names
        self.filter: MacroFilter = filter_named(d.filter)
        variables = clustering_variables(names, d.clustering)
        self._cidx, self._cweight = clustering_vector_indices(names, variables, d.room_weight)
        vector = tuple(names[i] for i in self._cidx)
        self._band = _band_positions(names, self._cidx, self._cweight, d)
        self._room_pos = vector.index("room")
        return vector

    def seed(self, seed: np.random.SeedSequence | int) -> None:
        """Reset the agent's generator (and the random-subgoal control's, a stream of its own)."""
        super().seed(seed)
        ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        self._control = np.random.default_rng(
            np.random.SeedSequence(ss.entropy, spawn_key=(*ss.spawn_key, _CONTROL_KEY))
        )

    def _clustering_settings(self) -> dict:
        return {
            "threshold": self.discovery.cluster_threshold,
            "inv_cell": self.kmeans.inv_cell,  # the k-means grid's, shared
            "count_wins": self.filter.counts_greedy_wins,
        }

    @property
    def subgoal_clusters(self) -> np.ndarray:
        """The subgoal cluster of each macro (the one it was derived from, for band subgoals;
        a view)."""
        return self.bank.subgoal_codes[0][K.SG_CLUSTER, : self.n_macros]

    @property
    def available_steps(self) -> np.ndarray:
        """Per macro, steps at which it was available (a view; counted when the filter asks)."""
        return self.bank.stats.ints[K.MS_AVAILABLE, : self.n_macros]

    @property
    def greedy_wins(self) -> np.ndarray:
        """Per macro, available steps at which its main value beat every primitive's (a view;
        counted when the filter asks)."""
        return self.bank.stats.ints[K.MS_GREEDY_WINS, : self.n_macros]

    @property
    def recent_success(self) -> np.ndarray:
        """Per macro, an exponential average of whether its last ~10 runs reached the subgoal
        (a view of the record the compiled step keeps)."""
        return self.bank.stats.floats[K.MS_RECENT, : self.n_macros]

    @property
    def banned_clusters(self) -> set[int]:
        """Subgoal clusters of dropped macros, never proposed again."""
        return self._banned

    # ---- the paper's steps -----------------------------------------------------------------
    def _vector(self, obs: np.ndarray) -> np.ndarray:
        return obs[self._cidx] * self._cweight

    def start(self, obs: np.ndarray) -> int:
        """Cluster the first observation and choose the first action."""
        obs = self._checked(obs)
        vector = self._vector(obs)
        km = self.kmeans  # an evaluation only looks the cluster up
        self._set_cluster(km.observe(vector) if self.learning else km.query(vector))
        self._state.ints[K.I_NCLUSTERS] = self.kmeans.n
        return super().start(obs)

    def _discover_and_prune(self, reward: float) -> bool:
        """check-for-peak and what follows, and the filter's pruning; whether macros changed."""
        changed = False
        if self.peaks.push(reward):  # check-for-peak: the previous step was a peak
            self.trajectories.close()
            changed = self._discover()
        if self.filter.prunes and self.t % self.filter.prune_every == 0:
            changed |= self._prune()
        return changed

    def step(self, reward: float, obs: np.ndarray) -> int:
        """One pass of Table 1; returns the next primitive action.

        Peaks depend on the rewards alone, so whether discovery (or pruning) runs this step is
        known beforehand; only then does the choice wait for Python.
        """
        obs = self._readable(obs)
        if type(reward) is not float:  # read as a number before the peak detector reads it
            reward = checked_reward(reward)
        if not self.learning:  # an evaluation: no clustering update, no discovery
            action = self._step(reward, obs, K.MODE_CLUSTER | K.MODE_ACT | K.MODE_FROZEN)
            self._set_cluster(int(self._state.ints[K.I_CLUSTER]))
            return action
        km = self.kmeans
        if km.n == km.capacity:
            km.grow()
        if km.version != self._grid_version:
            self._flat = None  # the centres were reallocated
        peak = self.peaks.would_peak(reward)
        prune = self.filter.prunes and (self.t + 1) % self.filter.prune_every == 0
        slow = peak or prune
        previous = self._previous_cluster
        action = self._step(reward, obs, K.MODE_CLUSTER | (0 if slow else K.MODE_ACT))
        self.trajectories.append(previous)  # after the step, which may refuse the observation
        km.n = int(self._state.ints[K.I_NCLUSTERS])
        self._set_cluster(int(self._state.ints[K.I_CLUSTER]))
        if not slow:
            self.peaks.push(reward)  # no peak: nothing else to do
            return action
        if not self._discover_and_prune(reward):
            return self._act(obs, 0)  # from the values the step left
        self._flat = None  # columns came or went
        return self._act(obs, K.ACT_VALUES)

    # ---- the run's compiled loop (``learning.run``) ----------------------------------------------
    def loop_chunk(self):
        """Steps of a run in compiled code (``kernels.loop.run_macro_q`` with acQuire's record:
        the loop stops before a step that discovers or prunes, or that needs a table grown,
        and :meth:`step` takes that one); ``None`` for a subclass that changed :meth:`step`."""
        if type(self).step is not AcquireMacrosAgent.step or self._forced:
            return None
        return self._chunk

    def _loop_record(self) -> tuple:
        every = self.filter.prune_every if self.filter.prunes else 0
        limits = np.array([1, every, self.kmeans.capacity, not self.learning], dtype=np.int64)
        t = self.trajectories
        return self.peaks.history, t.buffer, t.length, limits

    def loop_synced(self) -> None:
        """The cluster count and the current cluster, from the state the loop left."""
        self.kmeans.n = int(self._state.ints[K.I_NCLUSTERS])
        self._set_cluster(int(self._state.ints[K.I_CLUSTER]))

    def _clusters(self) -> K.Clusters:
        km = self.kmeans
        self._grid_version = km.version
        self._state.ints[K.I_NCLUSTERS] = km.n  # from here on the kernel counts them
        dims, _, head, links, q = km.grid
        return K.Clusters(
            km._centres, km._counts, self._cidx.astype(np.int64), self._cweight,
            np.zeros(len(self._cidx)), dims, head, links, q,
        )  # fmt: skip

    def _set_cluster(self, cluster: int) -> None:
        self._current[0] = cluster
        self._state.ints[K.I_CLUSTER] = cluster
        self.current_cluster = cluster
        self._previous_cluster = cluster

    def _discover(self) -> bool:
        """find-common-subsequences, then propose, filter and create per subgoal."""
        d = self.discovery
        created = False
        finished = self.trajectories.finished
        if self.graph is not None:  # a peer's subgoals, from the graph of visited clusters
            self.graph.add(finished[-1])
            found = graph_subgoals(self.graph, d.subgoal_source, self.kmeans.n, d.max_macros,
                                   self.t, self._control)  # fmt: skip
        else:
            found = find_common_subsequences(finished, d.k, d.min_support, d.edge_steps)
        if d.subgoal == "progress":  # a candidate whose trajectories show no progress drops out
            found = [g for g in found if self._find_progress(g, finished)]
        if d.subgoal_source.endswith("random"):  # a control: as many, of clusters at random
            found = [self._random_cluster(g) for g in found]
        seen_in = appearances(finished) if found else None
        proposals = [
            propose_new_subgoal_macro(
                g, self.kmeans.centres, self.kmeans.counts, finished, self.t, seen_in
            )
            for g in found
        ]
        if d.candidate_order == "nearest":
            proposals.sort(key=self._door_distance_of)  # stable: ties keep the support order
        for proposal in proposals:
            if self.filter_macro(proposal):
                self.create_new_macro(proposal)
                created = True
        return created

    def _find_progress(self, g: int, finished) -> Progress | None:
        """Keep (and return) the direction of progress through cluster ``g`` (``progress``), if
        its band is a place the robot is seldom in (``progress.room_cover``)."""
        d, km = self.discovery, self.kmeans
        raw = km.centres / self._cweight
        found = progress_candidates(
            g, finished, raw, self._ranges, self._room_pos, self._eligible, d.progress_toward,
            meet=d.progress_band == "meet",
            room_entry=d.progress_room != "never",
        )  # fmt: skip
        r = d.subgoal_radius_scale * float(np.sqrt(d.cluster_threshold))
        sensed = self._highs[self._cidx] if d.subgoal_rooms == "any" else None
        best = choose_progress(found, g, raw, km.counts, self._room_pos, r, sensed)
        if best is not None:
            self._progress[g] = best
        return best

    def _random_cluster(self, g: int) -> int:
        """The random-subgoal control's stand-in for candidate ``g``: a visited cluster drawn
        uniformly; a ``progress`` subgoal keeps ``g``'s entry and direction at its value."""
        r = int(self._control.integers(self.kmeans.n))
        if g in self._progress:  # its band's edge at its own value
            self._progress[r] = dataclasses.replace(self._progress[g], at=None)
        return r

    def filter_macro(self, proposal: MacroProposal) -> bool:
        """The configured filter-macro (:data:`~acquire_pymunk.discovery.filters.FILTERS`)."""
        return self.filter.accept(self, proposal)

    def create_new_macro(self, proposal: MacroProposal) -> int:
        """Add a macro whose subgoal is the proposal's cluster; learning goes on."""
        m = self.add_macro(self._subgoal_of(proposal))
        self.bank.records[m].extra.update(
            cluster=proposal.cluster,
            centre=proposal.centre.tolist(),
            support=proposal.support,
            visit_share=proposal.visit_share,
            room=self.room_of(proposal),
            band=self.band_of(proposal),
        )
        return m

    def _prune(self) -> bool:
        """Drop the macros the filter condemns; a dropped subgoal is never proposed again."""
        drop = self.filter.prune(self)
        for m, reason in reversed(drop):
            self._banned.add(int(self.subgoal_clusters[m]))
            rec = self.remove_macro(m)
            rec.extra.update(dropped_at=self.t, reason=reason)
            self.dropped.append(rec)
        return bool(drop)
