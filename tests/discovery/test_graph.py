"""The graph of visited clusters and the peers' subgoals on graphs whose answer is known."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

import acquire_pymunk as ap
from acquire_pymunk.discovery import graph as G
from acquire_pymunk.discovery.config import DiscoveryConfig
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments.registry import AGENT_KINDS


def _graph(edges) -> G.ClusterGraph:
    g = G.ClusterGraph()
    g.add(np.array([(a, b, -1) for a, b in edges]).ravel())  # -1: no transition between edges
    return g


def _two_rooms_and_a_door(size: int) -> tuple[G.ClusterGraph, int]:
    """Two cliques of ``size`` joined through one door cluster (the last)."""
    rooms = [range(0, size), range(size, 2 * size)]
    edges = [(a, b) for r in rooms for a in r for b in r if a < b]
    door = 2 * size
    return _graph([*edges, (0, door), (door, size)]), door + 1


def test_the_graph_keeps_each_transition_once_and_skips_steps_in_no_cluster():
    g = G.ClusterGraph()
    g.add(np.array([3, 3, 1, -1, 2, 1, 3]))
    g.add(np.array([1, 3, 5]))
    assert g.edges().tolist() == [[1, 2], [1, 3], [3, 5]]
    w = g.adjacency(4).toarray()  # clusters beyond n are left out
    assert w.tolist() == [[0, 0, 0, 0], [0, 0, 1, 1], [0, 1, 0, 0], [0, 1, 0, 0]]


@pytest.mark.parametrize("size", [5, 250])  # dense and Lanczos eigenvectors
def test_betweenness_finds_the_door_and_eigenoptions_the_far_ends(size):
    g, n = _two_rooms_and_a_door(size)
    rng = np.random.default_rng(0)
    # 0, the door and `size` carry every path between the rooms: exactly, the door the most
    # (a neighbour of it, at most, where a sample of sources estimates it)
    found = G.betweenness_subgoals(g, n, 3, rng)
    assert found == [n - 1] if n <= G.BETWEENNESS_SOURCES else found[0] in (0, n - 1, size)
    first, second = G.eigen_subgoals(g, n, 2)
    assert {first < size, second < size} == {True, False}  # one in each room
    assert n - 1 not in (first, second)


def test_the_largest_component_alone_is_used_and_a_tiny_graph_gives_none():
    g, n = _two_rooms_and_a_door(5)
    g.add(np.array([20, 21]))  # a stray pair of clusters
    assert all(c < n for c in G.eigen_subgoals(g, 22, 20))
    assert G.eigen_subgoals(_graph([(0, 1)]), 2, 4) == []


def test_refreshes_come_after_the_first_ten_thousand_steps_then_at_each_doubling():
    g, n = _two_rooms_and_a_door(5)
    rng = np.random.default_rng(0)
    due = [t for t in range(0, 100_001, 500) if G.graph_subgoals(g, "eigen", n, 4, t, rng)]
    assert due == [10_000, 20_000, 40_000, 80_000]


def test_a_graph_source_needs_cluster_subgoals_and_keeps_no_graph_otherwise():
    with pytest.raises(ConfigError, match="subgoal_source = 'eigen'"):
        DiscoveryConfig(subgoal_source="eigen", subgoal="progress")
    env = ap.ForagingEnv("two_rooms")
    assert AGENT_KINDS["acquire"].build(env).graph is None
    assert AGENT_KINDS["betweenness"].build(env).graph is not None


def test_a_peer_and_its_control_make_macros_at_the_same_steps():
    """Until the first refresh both behave alike; then the control's subgoals are others."""
    made = {}
    for name in ("eigenoptions", "eigenoptions-random"):
        env = ap.ForagingEnv("two_rooms")
        agent = AGENT_KINDS[name].build(env)
        ap.run_agent(env, agent, 15_000, 3)
        made[name] = ([m.created_at for m in agent.macros], agent.subgoal_clusters.tolist())
        assert agent.graph.refreshed_at >= G.FIRST_REFRESH and len(agent.graph.keys) > 100
    (steps_a, goals_a), (steps_b, goals_b) = made.values()
    assert steps_a[0] == steps_b[0] and goals_a != goals_b


@pytest.mark.parametrize("peer", ["betweenness", "louvain"])
def test_a_saved_peer_continues_and_an_older_file_without_a_graph_loads(tmp_path, peer):
    env = ap.ForagingEnv("two_rooms")
    whole = ap.run_agent(env, AGENT_KINDS[peer].build(env), 24_000, 1)
    env = ap.ForagingEnv("two_rooms")
    agent = AGENT_KINDS[peer].build(env)
    first = ap.run_agent(env, agent, 12_000, 1)
    assert len(agent.macros) > 0  # its first refresh made macros
    back = ap.load_agent(ap.save_agent(agent, tmp_path / "peer.npz"))
    np.testing.assert_array_equal(back.graph.keys, agent.graph.keys)
    assert back.graph.refreshed_at == agent.graph.refreshed_at >= G.FIRST_REFRESH
    env = ap.load_env(ap.save_env(env, tmp_path / "env.npz"))
    second = ap.run_agent(env, back, 12_000, resume=True)  # refreshes again, at 20k
    assert back.graph.refreshed_at >= 2 * G.FIRST_REFRESH
    np.testing.assert_array_equal(whole.rewards, np.concatenate([first.rewards, second.rewards]))
    plain = AGENT_KINDS["acquire"].build(ap.ForagingEnv("two_rooms"))
    path = ap.save_agent(plain, tmp_path / "plain.npz")
    _drop_field(path, "graph")
    assert ap.load_agent(path).graph is None


def _drop_field(path, field: str) -> None:
    """Rewrite a saved agent as one written before ``field`` existed."""
    import zipfile

    with zipfile.ZipFile(path) as z:
        members = {n: z.read(n) for n in z.namelist()}
    header = json.loads(np.load(path)["__header__"].tobytes())
    state = header["root"]["v"]
    assert field in state
    del state[field]
    buf = json.dumps(header).encode()
    import io

    out = io.BytesIO()
    np.save(out, np.frombuffer(buf, dtype=np.uint8))
    members["__header__.npy"] = out.getvalue()
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in members.items():
            z.writestr(name, data)


@pytest.mark.parametrize("edit", ["beyond", "unsorted", "self"])
def test_a_damaged_graph_is_refused_in_one_line(tmp_path, edit):
    env = ap.ForagingEnv("two_rooms")
    agent = AGENT_KINDS["eigenoptions"].build(env)
    ap.run_agent(env, agent, 3_000, 1)
    keys = agent.graph.keys
    assert len(keys) > 10
    agent.graph.keys = {
        "beyond": keys + (agent.kmeans.n + 5),  # edges of clusters the agent does not have
        "unsorted": keys[::-1].copy(),
        "self": np.array([7 * (1 << 32) + 7]),  # a cluster joined to itself
    }[edit]
    path = ap.save_agent(agent, tmp_path / "bad.npz")
    with pytest.raises(ConfigError, match="graph"):
        ap.load_agent(path)


@pytest.mark.parametrize("sampled", [False, True])
def test_compiled_betweenness_is_networkxs_to_the_last_bit(sampled):
    """The same centralities as ``networkx.betweenness_centrality`` (endpoints excluded,
    normalized; from the same sampled sources), on graphs like a run's: a grid of rooms' worth of
    clusters with random extra edges, node ids out of order."""
    nx = pytest.importorskip("networkx")
    rng = np.random.default_rng(11)
    for size in (5, 40, 300):
        side = int(np.sqrt(size)) + 1
        ids = rng.permutation(side * side)
        pairs = [(ids[i], ids[i + 1]) for i in range(side * side - 1) if (i + 1) % side]
        pairs += [(ids[i], ids[i + side]) for i in range(side * side - side)]
        pairs += [tuple(rng.choice(side * side, 2, replace=False)) for _ in range(size // 4)]
        g = G.ClusterGraph()
        for a, b in pairs:
            g.add(np.array([a, b]))
        e = g.edges()
        draw = np.random.default_rng(5) if sampled else None
        nodes, ours = G.betweenness(e, G.BETWEENNESS_SOURCES if sampled else None, draw)
        graph = nx.Graph()
        graph.add_edges_from(e.tolist())
        k = G.BETWEENNESS_SOURCES if sampled and len(graph) > G.BETWEENNESS_SOURCES else None
        seed = int(np.random.default_rng(5).integers(2**31)) if k else None
        theirs = nx.betweenness_centrality(graph, k=k, seed=seed)
        assert nodes == list(theirs)
        assert [float(ours[v]) for v in nodes] == list(theirs.values())  # exact, not approx
        peaks = [v for v, c in theirs.items()
                 if c > 0 and all(theirs[u] <= c for u in graph.neighbors(v))]  # fmt: skip
        peaks.sort(key=lambda v: (-theirs[v], v))
        found = G.betweenness_subgoals(g, side * side, 10**6, np.random.default_rng(5) if sampled
                                       else None)  # fmt: skip
        assert found == peaks


def _ring_of_cliques(cliques: int, size: int) -> G.ClusterGraph:
    """``cliques`` cliques of ``size`` clusters, clique i's last joined to clique i+1's first."""
    edges = [(c * size + a, c * size + b) for c in range(cliques)
             for a in range(size) for b in range(a + 1, size)]  # fmt: skip
    edges += [(c * size + size - 1, ((c + 1) % cliques) * size) for c in range(cliques)]
    return _graph(edges)


def _modularity(w, label) -> float:
    """Newman's modularity of a partition of the graph of adjacency ``w`` (resolution 1)."""
    w = w.toarray().astype(float)
    k, two_m = w.sum(axis=1), w.sum()
    same = label[:, None] == label[None, :]
    return float(((w - np.outer(k, k) / two_m) * same).sum() / two_m)


def test_louvain_finds_a_ring_of_cliques_and_coarsens_level_by_level():
    cliques, size = 8, 6
    g = _ring_of_cliques(cliques, size)
    w = g.adjacency(cliques * size)
    levels = G.louvain_levels(w, np.random.default_rng(3))
    first = levels[0]  # the cliques
    assert np.bincount(first).tolist() == [size] * cliques
    assert all(len(set(first[c * size : (c + 1) * size])) == 1 for c in range(cliques))
    counts = [int(label.max()) + 1 for label in levels]
    assert counts == sorted(counts, reverse=True) and len(set(counts)) == len(counts)
    scores = [_modularity(w, label) for label in levels]
    assert scores == sorted(scores)  # each level's merges raise modularity
    for fine, coarse in itertools.pairwise(levels):  # a coarser level only merges communities
        assert all(len(set(coarse[fine == c])) == 1 for c in range(int(fine.max()) + 1))


def test_louvain_subgoals_are_the_entrances_between_communities():
    """Two rooms and a door: the first skills end at the ends of the one edge the rooms'
    communities share, each the entrance of the other's room."""
    g, n = _two_rooms_and_a_door(5)
    found = G.louvain_subgoals(g, n, 4, np.random.default_rng(0))
    door, first_room, second_room = n - 1, 0, 5  # the door's neighbours: 0 and 5
    assert len(found) == 2 and set(found) < {door, first_room, second_room}
    assert G.louvain_subgoals(_graph([(0, 1)]), 2, 4, np.random.default_rng(0)) == []


def test_louvain_is_as_good_as_networkxs_on_graphs_like_a_runs():
    """Its communities' modularity within 2 % of ``networkx.community.louvain_communities``'s,
    on grids of clusters with random extra edges (the same algorithm; node orders differ)."""
    nx = pytest.importorskip("networkx")
    rng = np.random.default_rng(11)
    for side in (6, 20):
        ids = rng.permutation(side * side)
        pairs = [(ids[i], ids[i + 1]) for i in range(side * side - 1) if (i + 1) % side]
        pairs += [(ids[i], ids[i + side]) for i in range(side * side - side)]
        pairs += [tuple(rng.choice(side * side, 2, replace=False)) for _ in range(side)]
        g = _graph(pairs)
        w = g.adjacency(side * side)
        ours = G.louvain_levels(w, np.random.default_rng(2))[-1]
        graph = nx.Graph(g.edges().tolist())
        theirs = nx.community.modularity(graph, nx.community.louvain_communities(graph, seed=2))
        mine = nx.community.modularity(graph, [set(np.flatnonzero(ours == c).tolist())
                                               for c in range(int(ours.max()) + 1)])  # fmt: skip
        assert mine == pytest.approx(_modularity(w, ours), abs=1e-12)
        assert mine >= 0.98 * theirs
