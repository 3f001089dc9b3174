"""The graph of visited clusters, and the subgoals the field's graph methods find on it.

The clusters acQuire keeps are the states of a learned, discrete model of the world; an edge
joins two clusters when one step's observation fell in one and the next step's in the other.
On that graph three of the field's reward-free option-discovery methods choose subgoals, which
the same macro learner then pursues exactly as it pursues acQuire's (only where the subgoals
come from differs):

- **eigenoptions** (Machado, Bellemare & Bowling 2017, *A Laplacian Framework for Option
  Discovery in Reinforcement Learning*; Machado et al. 2018, with the successor representation;
  the covering cycle of Machado, Barreto, Precup & Bowling 2023): the eigenvectors of the
  graph's Laplacian with the smallest non-zero eigenvalues, and for each the clusters where it
  is largest and smallest (an eigenoption for ``e`` and one for ``-e`` end there);
- **betweenness** (Şimşek & Barto 2008, *Skill Characterization Based on Betweenness*):
  the clusters whose betweenness centrality is a local maximum (no neighbour's is higher),
  most central first (Brandes's algorithm, compiled: ``kernels.brandes``);
- **Louvain skills** (Evans & Şimşek 2023, *Creating Multi-Level Skill Hierarchies in
  Reinforcement Learning*): Louvain's hierarchy of communities (Blondel et al. 2008), and a skill
  from each community to each neighbouring one, coarsest level first. The macro learner pursues
  one cluster per macro, so the skill from community A to B ends at the cluster of B that A's
  transitions enter most often (its entrance from A).

The graph is unweighted, as the papers' state-transition graphs are: an edge seen once counts as
an edge seen a thousand times.

>>> g = ClusterGraph()
>>> g.add(np.array([0, 1, 1, 2, 3, 4, -1, 4]))  # a corridor 0-1-2-3-4 (-1: in no cluster)
>>> g.edges().tolist()
[[0, 1], [1, 2], [2, 3], [3, 4]]
>>> eigen_subgoals(g, 5, 2), betweenness_subgoals(g, 5, 2)  # its two ends; its middle
([4, 0], [2])
>>> g = ClusterGraph()  # two triangles, 0-1-2 and 3-4-5, joined by the edge 2-3
>>> g.add(np.array([0, 1, 2, 0, -1, 3, 4, 5, 3, -1, 2, 3]))
>>> louvain_subgoals(g, 6, 4, np.random.default_rng(0))  # each triangle's entrance
[3, 2]
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "BETWEENNESS_SOURCES",
    "DENSE",
    "FIRST_REFRESH",
    "ClusterGraph",
    "betweenness",
    "betweenness_subgoals",
    "eigen_subgoals",
    "graph_subgoals",
    "louvain_levels",
    "louvain_subgoals",
]

FIRST_REFRESH = 10_000
"""The step after which a graph source first chooses subgoals (then whenever the step count has
doubled since it last did)."""

_SHIFT = np.int64(1 << 32)
"""An edge ``(a, b)``, ``a < b``, is kept as the key ``a · 2³² + b``."""


class ClusterGraph:
    """The undirected graph of transitions between clusters, grown trajectory by trajectory."""

    def __init__(self) -> None:
        self.keys = np.zeros(0, dtype=np.int64)
        """The edges' keys, sorted and unique."""
        self.refreshed_at = 0
        """The step its subgoals were last chosen at (0: never)."""

    def add(self, clusters: np.ndarray) -> None:
        """Add the transitions of a trajectory (its steps' clusters; -1: a step in none)."""
        c = np.asarray(clusters, dtype=np.int64)
        a, b = c[:-1], c[1:]
        keep = (a != b) & (a >= 0) & (b >= 0)
        lo, hi = np.minimum(a[keep], b[keep]), np.maximum(a[keep], b[keep])
        new = np.unique(lo * _SHIFT + hi)
        at = np.searchsorted(self.keys, new)
        seen = at < len(self.keys)
        seen[seen] = self.keys[at[seen]] == new[seen]
        if not seen.all():  # an insert into the sorted keys: far cheaper than their union
            self.keys = np.insert(self.keys, at[~seen], new[~seen])

    def edges(self) -> np.ndarray:
        """``(edges, 2)``: each edge's clusters, the smaller first."""
        return np.column_stack([self.keys // _SHIFT, self.keys % _SHIFT])

    def adjacency(self, n: int):
        """The ``(n, n)`` 0/1 adjacency matrix of clusters ``0 … n-1`` (``scipy.sparse``, CSR)."""
        import scipy.sparse as sp

        e = self.edges()
        e = e[(e < n).all(axis=1)]
        w = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
        return (w + w.T).tocsr()


DENSE = 400
"""Up to this many clusters the Laplacian's eigenvectors are found densely (``eigh``), beyond
it by Lanczos iteration from a fixed start (``eigsh``: the graph has thousands of clusters)."""
BETWEENNESS_SOURCES = 64
"""Shortest paths from this many clusters, drawn from the agent's stream, estimate betweenness
(Brandes & Pich 2007; networkx's ``k``): exact Brandes costs a pass over every edge from every
cluster, about an hour in Python on the graph of a million-step run."""


def _component(w) -> np.ndarray:
    """The clusters of the largest connected component (the first, of equal ones)."""
    from scipy.sparse.csgraph import connected_components

    _, label = connected_components(w, directed=False)
    return np.flatnonzero(label == int(np.argmax(np.bincount(label))))


def _smallest(normalized_adjacency, k: int) -> np.ndarray:
    """The ``k`` eigenvectors of a normalized adjacency with the largest eigenvalues (the
    normalized Laplacian's smallest), largest first."""
    m = normalized_adjacency
    if m.shape[0] <= DENSE:
        _, vectors = np.linalg.eigh(m.toarray())
        return vectors[:, ::-1][:, :k]
    from scipy.sparse.linalg import eigsh

    values, vectors = eigsh(m, k=k, which="LA", v0=np.ones(m.shape[0]))
    return vectors[:, np.argsort(-values, kind="stable")]


def eigen_subgoals(graph: ClusterGraph, n: int, count: int) -> list[int]:
    """Up to ``count`` subgoal clusters of eigenoptions on the graph's largest component: for
    each eigenvector of the random-walk Laplacian ``I - D⁻¹W`` (the normalized Laplacian's,
    scaled by ``D^-1/2``; a random walk's successor representation has the same ones), from the
    smallest non-zero eigenvalue on, its largest and its smallest entry. (The normalized
    Laplacian's own vectors weigh a cluster by the root of its degree, which moves the extremes
    off the graph's ends.) An eigenvector's sign is fixed by making its largest magnitude
    positive, so the order is reproducible."""
    w = graph.adjacency(n)
    nodes = _component(w)
    if len(nodes) < 3:
        return []
    w = w[nodes][:, nodes]
    inv = 1.0 / np.sqrt(np.asarray(w.sum(axis=1)).ravel())
    import scipy.sparse as sp

    vectors = _smallest(sp.diags(inv) @ w @ sp.diags(inv), min(count // 2 + 2, len(nodes) - 1))
    found: list[int] = []
    for k in range(1, vectors.shape[1]):
        e = vectors[:, k] * inv
        e = e if e[np.argmax(np.abs(e))] > 0 else -e
        for i in (int(np.argmax(e)), int(np.argmin(e))):
            if int(nodes[i]) not in found:
                found.append(int(nodes[i]))
    return found[:count]


def betweenness_subgoals(
    graph: ClusterGraph, n: int, count: int, rng: np.random.Generator | None = None
) -> list[int]:
    """Up to ``count`` subgoal clusters at local maxima of betweenness centrality (a cluster
    none of whose neighbours is more central, and that lies on some shortest path), most central
    first (ties by index); estimated from :data:`BETWEENNESS_SOURCES` clusters drawn by ``rng``
    where the graph has more (exact without ``rng``)."""
    e = graph.edges()
    e = e[(e < n).all(axis=1)]
    if not len(e):
        return []
    nodes, centrality = betweenness(e, BETWEENNESS_SOURCES if rng is not None else None, rng)
    c = centrality
    lower = np.zeros(len(c), dtype=bool)  # a neighbour is more central (.at: ids repeat)
    np.logical_or.at(lower, e[:, 0], c[e[:, 1]] > c[e[:, 0]])
    np.logical_or.at(lower, e[:, 1], c[e[:, 0]] > c[e[:, 1]])
    peaks = [int(v) for v in nodes if c[v] > 0 and not lower[v]]
    peaks.sort(key=lambda v: (-c[v], v))
    return peaks[:count]


def betweenness(
    edges: np.ndarray, k: int | None, rng: np.random.Generator | None
) -> tuple[list[int], np.ndarray]:
    """The nodes of the graph of ``edges`` (in their first edge's order) and every node's
    normalized betweenness centrality, endpoints excluded (indexed by node), from ``k`` sources
    drawn with a seed from ``rng`` where the graph has more than ``k`` nodes (else exact): the
    numbers networkx's ``betweenness_centrality(G, k=k, seed=seed)`` gives for the graph built
    from ``edges`` in order (``kernels.brandes``)."""
    import random

    from acquire_pymunk.learning.kernels.brandes import accumulate_betweenness

    nodes = list(dict.fromkeys(edges.ravel().tolist()))
    size = int(edges.max()) + 1
    both = np.concatenate([edges, edges[:, ::-1]])  # each edge from either end
    rank = np.concatenate([2 * np.arange(len(edges)), 2 * np.arange(len(edges)) + 1])
    by = np.lexsort((rank, both[:, 0]))  # neighbours in the order their edges came
    indices = both[by, 1].astype(np.int64)
    indptr = np.zeros(size + 1, dtype=np.int64)
    np.cumsum(np.bincount(both[:, 0], minlength=size), out=indptr[1:])
    sampled = k is not None and rng is not None and len(nodes) > k
    seed = int(rng.integers(2**31)) if sampled else None
    sources = random.Random(seed).sample(nodes, k) if sampled else nodes
    b = np.zeros(size)
    accumulate_betweenness(indptr, indices, np.array(sources, dtype=np.int64), b, np.zeros(size),
                           np.full(size, -1, dtype=np.int64), np.zeros(size),
                           np.zeros(size, dtype=np.int64))  # fmt: skip
    return nodes, _rescale(b, len(nodes), sources if sampled else None)


def _rescale(b: np.ndarray, n: int, sampled: list[int] | None) -> np.ndarray:
    """networkx's normalization of betweenness without endpoints: by the (s, t) pairs a path
    through a node could join, counted from the sources (a source cannot be its own target)."""
    big_n = n - 1
    if big_n < 2:
        return b
    if sampled is None:
        return b * (1 / (big_n * (big_n - 1)))
    k = len(sampled)
    scale = np.full(len(b), 1 / (k * (big_n - 1)))
    scale[sampled] = 1 / ((k - 1) * (big_n - 1)) if k > 1 else np.nan
    return b * scale


def graph_subgoals(
    graph: ClusterGraph, source: str, n: int, count: int, t: int, rng: np.random.Generator
) -> list[int]:
    """The subgoals ``source`` (``eigen…``, ``betweenness…`` or ``louvain…``) chooses at step
    ``t`` of a run whose k-means holds ``n`` clusters: none unless a refresh is due
    (``FIRST_REFRESH``, then each doubling of the step count), which it records."""
    if t < max(FIRST_REFRESH, 2 * graph.refreshed_at):
        return []
    graph.refreshed_at = t
    if source.startswith("eigen"):
        return eigen_subgoals(graph, n, count)
    if source.startswith("louvain"):
        return louvain_subgoals(graph, n, count, rng)
    return betweenness_subgoals(graph, n, count, rng)


def louvain_subgoals(
    graph: ClusterGraph, n: int, count: int, rng: np.random.Generator
) -> list[int]:
    """Up to ``count`` subgoal clusters of Louvain skills on the graph's largest component: for
    each level of :func:`louvain_levels`, coarsest first, and each ordered pair ``(A, B)`` of its
    neighbouring communities, most edges between them first (ties by ``A``, then ``B``), the
    cluster of ``B`` with the most edges from ``A`` (ties: the smallest)."""
    w = graph.adjacency(n)
    nodes = _component(w)
    if len(nodes) < 3:
        return []
    w = w[nodes][:, nodes].tocoo()
    a, b = w.row.astype(np.int64), w.col.astype(np.int64)
    found: list[int] = []
    for label in reversed(louvain_levels(w.tocsr(), rng)):
        for entrance in _entrances(a, b, label):
            if int(nodes[entrance]) not in found:
                found.append(int(nodes[entrance]))
        if len(found) >= count:  # the finer levels' skills would be cut off
            break
    return found[:count]


def _entrances(a: np.ndarray, b: np.ndarray, label: np.ndarray) -> list[int]:
    """Each ordered pair of neighbouring communities' entrance (see :func:`louvain_subgoals`),
    from the edges ``a[i] → b[i]`` (both directions of each) and every node's community."""
    cross = label[a] != label[b]
    size, nodes = int(label.max()) + 1, len(label)
    pair = label[a[cross]] * size + label[b[cross]]  # (from A, into B)
    if not len(pair):
        return []
    key, count = np.unique(pair * nodes + b[cross], return_counts=True)
    best: dict[int, tuple[int, int]] = {}  # pair: (edges into the cluster, the cluster)
    cut: dict[int, int] = {}  # pair: the edges between its communities
    for k, c in zip(key.tolist(), count.tolist(), strict=True):
        p, v = divmod(k, nodes)
        cut[p] = cut.get(p, 0) + c
        if p not in best or c > best[p][0]:  # keys ascend: ties keep the smaller cluster
            best[p] = (c, v)
    order = sorted(best, key=lambda p: (-cut[p], divmod(p, size)))
    return [best[p][1] for p in order]


def louvain_levels(w, rng: np.random.Generator) -> list[np.ndarray]:
    """Louvain's partitions of the graph of symmetric integer adjacency ``w`` (CSR): each level's
    community of every node (numbered from 0), finest first, each level the communities of the
    one before merged by modularity's local moves (Blondel et al. 2008; resolution 1). Nodes are
    visited in an order drawn from ``rng``; gains are compared exactly, in integers."""
    import scipy.sparse as sp

    w = sp.csr_matrix(w, dtype=np.int64)
    of = np.arange(w.shape[0])
    levels: list[np.ndarray] = []
    while True:
        community = _local_moves(w, rng)
        _, community = np.unique(community, return_inverse=True)
        if community.max() + 1 == w.shape[0]:  # no node moved: the hierarchy is complete
            return levels
        of = community[of]
        levels.append(of)
        member = sp.csr_matrix(
            (np.ones(len(community), dtype=np.int64), (np.arange(len(community)), community))
        )
        w = (member.T @ w @ member).tocsr()


def _local_moves(w, rng: np.random.Generator) -> np.ndarray:
    """Louvain's first phase: move nodes, one at a time, to the neighbouring community that
    raises modularity most, until none does; every node's community."""
    indptr, indices, data = w.indptr, w.indices.tolist(), w.data.tolist()
    degree = np.asarray(w.sum(axis=1)).ravel().astype(np.int64).tolist()
    total = list(degree)  # each community's sum of degrees
    twice = sum(degree)  # 2m
    community = list(range(w.shape[0]))
    order = rng.permutation(w.shape[0]).tolist()
    moved = True
    while moved:
        moved = False
        for i in order:
            k, own = degree[i], community[i]
            total[own] -= k
            links: dict[int, int] = {own: 0}
            for at in range(indptr[i], indptr[i + 1]):
                j = indices[at]
                if j != i:
                    links[community[j]] = links.get(community[j], 0) + data[at]
            # the gain of joining c, times 2m²: links · 2m − total(c) · k (exact in integers)
            best = max(links, key=lambda c: (links[c] * twice - total[c] * k, c == own))
            total[best] += k
            if best != own:
                community[i], moved = best, True
    return np.array(community, dtype=np.int64)
