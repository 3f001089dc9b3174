"""How many trajectories each cluster appears in, away from their ends (find-common-subsequences).

``discovery.subgoals.find_common_subsequences`` is the rule's statement; this is its count, over
the trajectories laid end to end, so that a peak's discovery costs a pass over them.
"""

from __future__ import annotations

from acquire_pymunk._compiled import kernel

__all__ = ["trajectory_support"]


@kernel
def trajectory_support(flat, starts, edge_steps, support, edges, seen):
    """For trajectories ``flat[starts[i]:starts[i + 1]]`` of cluster ids below ``len(support)``:
    ``support[c]`` += the trajectories whose middle (``traj[edge_steps : max(edge_steps, len -
    edge_steps)]``) holds ``c``, and ``edges[c]`` set where ``c`` is among the first or last
    ``edge_steps`` of any. ``seen`` (as long as ``support``, all -1) is scratch."""
    for i in range(starts.shape[0] - 1):
        a, b = starts[i], starts[i + 1]
        n = b - a
        for t in range(a, a + min(n, edge_steps)):
            edges[flat[t]] = True
        if edge_steps:
            for t in range(a + max(0, n - edge_steps), b):
                edges[flat[t]] = True
        for t in range(a + min(n, edge_steps), a + min(n, max(edge_steps, n - edge_steps))):
            c = flat[t]
            if seen[c] != i:
                seen[c] = i
                support[c] += 1
