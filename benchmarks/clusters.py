"""The nearest-cluster search's cost against the number of clusters it searches.

    python benchmarks/clusters.py [--steps N]

One core, analytic backend, two_rooms. The robot roams with random actions for ``N`` steps (forward
accelerations as likely as any); acQuire's clustering vectors of those steps are clustered online
with the default threshold and grid, as the compiled step does. The clusters are frozen when
their number reaches 200, 500, 1,000 and 2,000, and at the end; each frozen set is then searched
for the same queries (the last 100,000 vectors, each search starting from the previous answer, as
the step does), best of three passes. A search whose cost followed the number of clusters would
slow down the table; the grid's cost follows the clusters near a query.
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

import acquire_pymunk as ap
from acquire_pymunk.discovery import AdaptiveKMeans
from acquire_pymunk.experiments.registry import AGENT_KINDS
from acquire_pymunk.learning.kernels import clusters as K

SIZES = (200, 500, 1000, 2000, 10**9)
QUERIES = 100_000


def clustering_vectors(steps: int, seed: int = 0) -> tuple[np.ndarray, AdaptiveKMeans]:
    """The clustering vectors of a random walk, and a fresh k-means of the default agent's."""
    env = ap.ForagingEnv("two_rooms", backend="analytic")
    agent = AGENT_KINDS["acquire"].build(env)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = np.empty((steps, len(obs)))
    for t, a in enumerate(rng.integers(env.action_space.n, size=steps)):
        obs, *_ = env.step(int(a))
        out[t] = obs
    return out[:, agent._cidx] * agent._cweight, agent.kmeans


@numba.njit
def _cluster(vectors, centres, counts, dims, inv_cell, head, links, q, threshold, most):
    """Cluster ``vectors`` in order until ``most`` clusters exist: (clusters, vectors used)."""
    n, cur, i = 0, -1, 0
    while i < vectors.shape[0] and n < most:
        j, d = K.grid_nearest(centres, vectors[i], dims, inv_cell, head, links, q, threshold, cur)
        cur, n = K.cluster_update(centres, counts, n, vectors[i], j, d, threshold, dims,
                                  inv_cell, head, links, q)  # fmt: skip
        i += 1
    return n, i


@numba.njit
def _search(vectors, centres, dims, inv_cell, head, links, q, threshold):
    """Search every vector (no update), each from the previous answer within the threshold."""
    cur, total = -1, 0
    for i in range(vectors.shape[0]):
        j, d = K.grid_nearest(centres, vectors[i], dims, inv_cell, head, links, q, threshold, cur)
        cur = j if d <= threshold else -1
        total += j
    return total


def search_cost(vectors: np.ndarray, template: AdaptiveKMeans, most: int) -> tuple[int, float]:
    """Clusters made from ``vectors`` (up to ``most``) and µs per search of the last queries."""
    km = AdaptiveKMeans(template.dim, template.threshold, capacity=1 << 15,
                        grid_dims=template.grid_dims)  # fmt: skip
    dims, inv_cell, head, links, q = km.grid
    build, queries = vectors[:-QUERIES], vectors[-QUERIES:]
    n, _ = _cluster(build, km._centres, km._counts, dims, inv_cell, head, links, q, km.threshold,
                    most)  # fmt: skip
    _search(queries[:10], km._centres, dims, inv_cell, head, links, q, km.threshold)  # compile
    best = np.inf
    for _ in range(3):
        t = time.perf_counter()
        _search(queries, km._centres, dims, inv_cell, head, links, q, km.threshold)
        best = min(best, time.perf_counter() - t)
    return n, best / len(queries) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=600_000)
    args = parser.parse_args()
    vectors, template = clustering_vectors(args.steps)
    print("| clusters | µs per search | against 200 |\n|---|---|---|")
    first = None
    for most in SIZES:
        n, us = search_cost(vectors, template, most)
        first = first or us
        print(f"| {n:,} | {us:.3f} | {us / first:.2f} × |")


if __name__ == "__main__":
    main()
