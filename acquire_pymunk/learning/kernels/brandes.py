"""Betweenness centrality from a set of sources in compiled code (Brandes 2001; sampled sources,
Brandes & Pich 2007), for ``discovery.graph.betweenness_subgoals``.

The graph is unweighted and undirected, in compressed rows (``indptr``, ``indices``) whose
neighbours keep the order their edges were added in. From each source a breadth-first search
counts shortest paths (``sigma``) in the order networkx's ``betweenness_centrality`` visits the
nodes, and the dependencies are accumulated in reverse visiting order; a node's predecessors
are its neighbours one step nearer the source. Every sum adds the same numbers in the same order
as networkx's, so the centralities are the same to the last bit (a test checks).
"""

from __future__ import annotations

from acquire_pymunk._compiled import kernel

__all__ = ["accumulate_betweenness"]


@kernel
def accumulate_betweenness(indptr, indices, sources, betweenness, sigma, dist, delta, order):
    """Add each source's dependencies to ``betweenness`` (unscaled, endpoints excluded).
    ``sigma``, ``delta`` (0.0), ``dist`` (-1) and ``order`` are per-node scratch, left reset."""
    for s in sources:
        head, tail = 0, 1
        order[0] = s
        dist[s] = 0
        sigma[s] = 1.0
        while head < tail:  # breadth first: counts of shortest paths
            v = order[head]
            head += 1
            for e in range(indptr[v], indptr[v + 1]):
                w = indices[e]
                if dist[w] < 0:
                    dist[w] = dist[v] + 1
                    order[tail] = w
                    tail += 1
                if dist[w] == dist[v] + 1:
                    sigma[w] += sigma[v]
        for i in range(tail - 1, -1, -1):  # dependencies, farthest first
            w = order[i]
            coeff = (1.0 + delta[w]) / sigma[w]
            for e in range(indptr[w], indptr[w + 1]):
                v = indices[e]
                if dist[v] == dist[w] - 1:
                    delta[v] += sigma[v] * coeff
            if w != s:
                betweenness[w] += delta[w]
        for i in range(tail):
            w = order[i]
            dist[w] = -1
            sigma[w] = 0.0
            delta[w] = 0.0
