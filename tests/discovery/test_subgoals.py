"""find-common-subsequences, propose, filter and create, on constructed trajectories."""

from __future__ import annotations

import numpy as np
import pytest

import acquire_pymunk as ap
from acquire_pymunk import ConfigError
from acquire_pymunk.discovery import (
    AcquireMacrosAgent,
    AutoFilter,
    AutoFilterConfig,
    DiscoveryConfig,
    MacroProposal,
    SubgoalMap,
    TrajectoryBuffer,
    appearances,
    chance_support,
    find_common_subsequences,
    near_doorway,
    paper_filter,
    propose_new_subgoal_macro,
    register_filter,
)
from acquire_pymunk.discovery.acquire import _band_positions


def trajectories(rng, n, shared=(), length=60, pool=1000):
    """Random cluster sequences; each also passes through the ``shared`` clusters mid-way."""
    out = []
    for _ in range(n):
        t = rng.integers(100, pool, size=length)
        for i, c in enumerate(shared):
            t[20 + 5 * i] = c
        out.append(t)
    return out


def test_trajectories_that_all_pass_one_cluster_give_that_subgoal():
    rng = np.random.default_rng(0)
    assert find_common_subsequences(trajectories(rng, 10, shared=[7])) == [7]


def test_trajectories_that_share_nothing_give_no_subgoal():
    rng = np.random.default_rng(1)
    assert find_common_subsequences(trajectories(rng, 10, pool=10**9)) == []


def test_support_threshold():
    rng = np.random.default_rng(2)
    ts = trajectories(rng, 8, shared=[7]) + trajectories(rng, 2, pool=10**9)
    assert find_common_subsequences(ts, min_support=0.8) == [7]  # in 8 of 10
    assert find_common_subsequences(ts, min_support=0.9) == []


def test_clusters_at_the_trajectory_ends_are_left_out():
    rng = np.random.default_rng(3)
    ts = trajectories(rng, 10, shared=[7, 8], pool=10**9)
    for t in ts:
        t[:3] = 5  # the food's neighbourhood at the start ...
        t[-3:] = 6  # ... and at the end
    assert find_common_subsequences(ts, edge_steps=10) == [7, 8]
    assert set(find_common_subsequences(ts, edge_steps=0)) == {5, 6, 7, 8}
    ts[4][2] = 7  # 7 seen near an end of one trajectory: a reward neighbourhood, left out
    assert find_common_subsequences(ts, edge_steps=10) == [8]


def test_nothing_is_proposed_before_k_trajectories():
    rng = np.random.default_rng(4)
    assert find_common_subsequences(trajectories(rng, 9, shared=[7]), k=10) == []


def test_only_the_last_k_trajectories_count():
    rng = np.random.default_rng(5)
    old = trajectories(rng, 10, shared=[7], pool=10**9)
    new = trajectories(rng, 10, shared=[8], pool=10**9)
    assert find_common_subsequences(old + new, k=10) == [8]


def proposal(cluster, centre):
    return MacroProposal(cluster, np.array(centre, float), 1.0, 0.01, 0)


def test_paper_filter_rejects_an_existing_or_nearby_subgoal_and_holds_max_macros():
    existing = [np.array([0.0, 0.0])]
    assert not paper_filter(proposal(3, [5.0, 5.0]), existing, [3], 5.0, 20)  # same cluster
    assert not paper_filter(proposal(4, [1.0, 2.0]), existing, [3], 5.0, 20)  # within distance
    assert paper_filter(proposal(4, [2.0, 2.0]), existing, [3], 5.0, 20)  # 8 > 5: new
    assert not paper_filter(proposal(4, [9.0, 9.0]), existing, [3], 5.0, 1)  # max_macros


def test_propose_measures_support_and_visit_share():
    counts = np.array([10, 30, 60])
    centres = np.arange(6.0).reshape(3, 2)
    ts = [np.array([0, 1]), np.array([2, 2]), np.array([1, 2])]
    p = propose_new_subgoal_macro(1, centres, counts, ts, t=42)
    assert (p.cluster, p.support, p.visit_share, p.proposed_at) == (1, 2 / 3, 0.3, 42)
    np.testing.assert_array_equal(p.centre, [2.0, 3.0])
    assert appearances(ts).tolist() == [1, 2, 2]  # each trajectory counts a cluster once
    for g in range(3):
        assert propose_new_subgoal_macro(g, centres, counts, ts, 42, appearances(ts)).support == (
            propose_new_subgoal_macro(g, centres, counts, ts, 42).support
        )


def test_chance_support():
    assert chance_support(0.0, 100) == 0.0
    assert chance_support(1.0, 5) == 1.0
    assert chance_support(0.01, 100) == pytest.approx(1 - 0.99**100)


def make_agent(**discovery):
    env = ap.ForagingEnv("two_rooms", backend="analytic")
    agent = AcquireMacrosAgent(
        env.scenario, env.observation_names, 13, discovery=DiscoveryConfig(**discovery)
    )
    return env, agent


def feed(agent, clusters_per_trajectory):
    """Drive the agent's discovery with constructed cluster sequences, one reward at each end."""
    agent.trajectories = TrajectoryBuffer(agent.discovery.k)  # only the constructed ones
    for traj in clusters_per_trajectory:
        for c in traj:
            agent.trajectories.append(int(c))
        agent.trajectories.close()
    return agent._discover()


def test_the_agent_creates_one_macro_per_new_subgoal_and_never_twice():
    env, agent = make_agent(filter="paper")  # the default allows one per room
    obs, _ = env.reset(seed=0)
    agent.start(obs)
    for _ in range(40):  # some real clusters so that ids 0..N exist
        agent.step(0.0, env.step(6)[0])
    rng = np.random.default_rng(0)
    shared = [1, 3]
    ts = [np.concatenate([[50] * 10, rng.permutation(shared), [51] * 10]) for _ in range(10)]
    assert feed(agent, ts)
    assert sorted(m.extra["cluster"] for m in agent.macros) == [1, 3]
    n_columns = agent.q.n_actions
    assert n_columns == 13 + agent.n_macros
    assert not feed(agent, ts)  # the same subgoals again: filtered out
    assert agent.n_macros == 2 and agent.q.n_actions == n_columns


def test_max_macros_holds():
    env, agent = make_agent(max_macros=1, cluster_threshold=0.01)
    obs, _ = env.reset(seed=0)
    agent.start(obs)
    for _ in range(40):
        agent.step(0.0, env.step(6)[0])
    ts = [np.array([50] * 10 + [1, 2, 3] + [51] * 10) for _ in range(10)]
    feed(agent, ts)
    assert agent.n_macros == 1


@pytest.mark.parametrize(
    ("discovery", "fewest", "most"),
    [
        pytest.param(
            {"filter": "paper", "subgoal_initiation": "anywhere"}, 3, 20, id="paper-filter"
        ),
        pytest.param({}, 2, 2, id="default-one-per-room"),
    ],
)
def test_a_short_two_rooms_run_creates_macros_near_the_doorway(discovery, fewest, most):
    env, agent = make_agent(**discovery)
    smap = SubgoalMap(env.scenario)
    rec = ap.run_agent(env, agent, 60_000, seed=0, observers=[smap])
    assert fewest <= len(rec.macros) <= most
    if agent.discovery.filter == "room":
        assert len({m.extra["room"] for m in rec.macros}) == len(rec.macros)
    summaries = [smap.summary(m.extra["cluster"]) for m in rec.macros]
    assert all(s.histogram.sum() > 0 for s in summaries)
    assert sum(s.near_doorway for s in summaries) >= len(summaries) / 2
    assert agent.q.n_actions == 13 + len(rec.macros)


def test_near_doorway_uses_the_worlds_doorways():
    two = ap.load_scenario("two_rooms")
    assert near_doorway(two, 10.0, 7.4) and not near_doorway(two, 10.0, 7.6)
    four = ap.load_scenario("four_rooms")
    assert near_doorway(four, 15.0, 11.0) and not near_doorway(two, 15.0, 11.0)


def test_bad_discovery_config():
    with pytest.raises(ConfigError, match="filter"):
        DiscoveryConfig(filter="magic")
    with pytest.raises(ConfigError, match="min_support"):
        DiscoveryConfig(min_support=1.5)


def warmed_agent(**discovery):
    env, agent = make_agent(**discovery)
    obs, _ = env.reset(seed=0)
    agent.start(obs)
    for _ in range(40):
        agent.step(0.0, env.step(6)[0])
    return env, agent


def test_auto_filter_rejects_a_region_visited_everywhere_and_keeps_a_bottleneck():
    _, agent = warmed_agent(filter="auto")
    agent.trajectories = TrajectoryBuffer(10)
    for _ in range(10):  # trajectories whose middles are 30 steps long
        for c in [50] * 10 + [60] * 30 + [51] * 10:
            agent.trajectories.append(c)
        agent.trajectories.close()
    common = MacroProposal(4, agent.kmeans.centres[4], 1.0, 0.2, 0)  # 20% of all visits
    rare = MacroProposal(5, agent.kmeans.centres[5], 1.0, 0.001, 0)
    assert not agent.filter_macro(common)  # chance support 1 - 0.8^30 = 0.999: no excess
    assert agent.filter_macro(rare)  # chance 0.03: excess 0.97


def test_auto_filter_prunes_a_macro_that_seldom_succeeds_and_never_proposes_it_again():
    quick = AutoFilter(AutoFilterConfig(prune_min_executions=10), name="auto-test-executions")
    register_filter(quick, replace=True)  # another set of thresholds is another filter
    _, agent = warmed_agent(filter="auto-test-executions")
    agent.create_new_macro(MacroProposal(3, agent.kmeans.centres[3], 1.0, 0.001, 0))
    record = agent.macros[0]
    record.executions, record.successes = 30, 2
    agent.recent_success[0] = 0.1  # a view of the record the compiled step keeps
    assert not agent._prune()  # too young to judge
    agent.t = record.created_at + quick.params.prune_age
    assert agent._prune()
    assert agent.n_macros == 0 and agent.q.n_actions == 13
    assert agent.dropped[0].extra["reason"] == "seldom reaches its subgoal"
    assert not agent.filter_macro(MacroProposal(3, agent.kmeans.centres[3], 1.0, 0.001, 0))


def test_paper_filter_never_prunes():
    env, agent = warmed_agent(filter="paper")
    agent.create_new_macro(MacroProposal(3, agent.kmeans.centres[3], 1.0, 0.001, 0))
    agent.macros[0].executions = 1000  # would be pruned by "auto"
    for _ in range(500):
        agent.step(0.0, env.step(0)[0])
    assert agent.n_macros == 1 and not agent.dropped


def test_recent_success_forgets_early_failures():
    from acquire_pymunk.learning.kernels.macros import record_end

    _, agent = warmed_agent(filter="auto")
    agent.create_new_macro(MacroProposal(3, agent.kmeans.centres[3], 1.0, 0.001, 0))
    assert agent.recent_success[0] == 1.0  # the benefit of the doubt
    state = agent._state.ints
    for _ in range(30):
        record_end(0, False, state, agent.bank.stats)  # fails while untrained ...
    assert agent.recent_success[0] == pytest.approx(0.9**30)
    for _ in range(30):
        record_end(0, True, state, agent.bank.stats)  # ... then learns to succeed
    assert agent.recent_success[0] > 0.95
    assert (agent.macros[0].executions, agent.macros[0].successes) == (0, 30)


def _centre(agent, room, door_distance):
    """A clustering-space centre in ``room`` at ``door_distance`` (other entries 1.0)."""
    names = [agent.names[i] for i in agent._cidx]
    centre = np.ones(len(names))
    centre[names.index("room")] = room * agent.discovery.room_weight
    centre[names.index("door_distance")] = door_distance
    return centre


def _obs(env, room, door_distance):
    obs = np.zeros(len(env.observation_names))
    obs[env.observation_names.index("room")] = room
    obs[env.observation_names.index("door_distance")] = door_distance
    return obs


@pytest.mark.parametrize(
    ("kind", "inside", "outside"),
    [
        ("approach", [0.0, 3.0, 3.0 + 5**0.5], [3.0 + 5**0.5 + 1e-9, 9.0]),
        ("region", [3.0 - 5**0.5, 3.0, 3.0 + 5**0.5], [0.0, 6.0]),
        ("doorway", [0.0, 1.0, 1.5], [1.5 + 1e-9, 3.0, 9.0]),  # doorway_radius 1.5, not d_c
        ("unreachable", [], [0.0, 3.0, 9.0]),
    ],
)
def test_band_subgoals_are_read_from_the_clusters_centre(kind, inside, outside):
    """A discovered subgoal of a heading-free kind holds by door distance in the cluster's room
    (radius √cluster_threshold = √5 at ``subgoal_radius_scale = 1``), whatever the sonars and
    the bearing say."""
    env, agent = make_agent(subgoal=kind, subgoal_radius_scale=1.0)
    agent.create_new_macro(MacroProposal(7, _centre(agent, 1, 3.0), 1.0, 0.01, 0))
    (goal,) = agent.bank.subgoals
    assert goal.name == f"{kind}-7" and agent.subgoal_clusters.tolist() == [7]
    for d in inside:
        assert goal.reached(_obs(env, 1, d)) and not goal.available(_obs(env, 1, d)), d
    for d in outside:
        assert not goal.reached(_obs(env, 1, d)) and goal.available(_obs(env, 1, d)), d
    assert not goal.reached(_obs(env, 0, 3.0))  # the other room


@pytest.mark.parametrize("initiation", ["outside", "anywhere"])
def test_a_whole_room_subgoal_holds_anywhere_in_its_room_and_starts_outside_it(initiation):
    """The ``whole_room`` diagnostic: reached at any door distance in the cluster's room, never
    in another room, and its macro may start only outside that room."""
    env, agent = make_agent(subgoal="whole_room", subgoal_initiation=initiation)
    agent.create_new_macro(MacroProposal(7, _centre(agent, 1, 3.0), 1.0, 0.01, 0))
    (goal,) = agent.bank.subgoals
    for d in [0.0, 3.0, 9.0, 1e6]:
        assert goal.reached(_obs(env, 1, d)) and not goal.available(_obs(env, 1, d)), d
        assert not goal.reached(_obs(env, 0, d)) and goal.available(_obs(env, 0, d)), d


def test_a_whole_room_subgoal_refuses_the_initiation_that_never_starts_it():
    with pytest.raises(ConfigError, match=r"subgoal_initiation = 'room'.*never lets a macro start"):
        DiscoveryConfig(subgoal="whole_room", subgoal_initiation="room")


def test_a_registered_band_kind_is_a_subgoal_discovered_macros_can_have():
    from acquire_pymunk.discovery.subgoals import (
        SUBGOAL_BANDS,
        SubgoalBand,
        register_subgoal_band,
    )

    register_subgoal_band(
        SubgoalBand("beyond", "farther than the cluster", lambda d, r, _: (d, 99))
    )
    try:
        env, agent = make_agent(subgoal="beyond")
        agent.create_new_macro(MacroProposal(7, _centre(agent, 1, 3.0), 1.0, 0.01, 0))
        (goal,) = agent.bank.subgoals
        assert goal.reached(_obs(env, 1, 4.0)) and not goal.reached(_obs(env, 1, 2.0))
        with pytest.raises(ConfigError, match="registered already"):
            register_subgoal_band(SUBGOAL_BANDS["beyond"])
    finally:
        del SUBGOAL_BANDS["beyond"]
    with pytest.raises(ConfigError, match="subgoal = 'beyond'"):
        DiscoveryConfig(subgoal="beyond")


def test_the_cluster_subgoal_compares_the_current_cluster():
    env, agent = make_agent(subgoal="cluster")
    agent.create_new_macro(MacroProposal(4, _centre(agent, 0, 2.0), 1.0, 0.01, 0))
    (goal,) = agent.bank.subgoals
    obs = _obs(env, 0, 2.0)
    agent._set_cluster(4)
    assert goal.reached(obs) and agent.bank.reached(obs, 4).tolist() == [True]
    agent._set_cluster(5)
    assert not goal.reached(obs) and goal.available(obs)


def test_the_subgoal_options_are_validated():
    with pytest.raises(ConfigError, match="subgoal"):
        DiscoveryConfig(subgoal="door")
    with pytest.raises(ConfigError, match="candidate_order"):
        DiscoveryConfig(candidate_order="closest")
    with pytest.raises(ConfigError, match="subgoal_radius_scale"):
        DiscoveryConfig(subgoal_radius_scale=0.0)


def test_band_macros_can_be_limited_to_their_room():
    env, agent = make_agent(subgoal="approach", subgoal_initiation="room")
    agent.create_new_macro(MacroProposal(7, _centre(agent, 1, 3.0), 1.0, 0.01, 0))
    (goal,) = agent.bank.subgoals
    assert goal.available(_obs(env, 1, 8.0)) and not goal.available(_obs(env, 0, 8.0))
    assert goal.reached(_obs(env, 1, 1.0)) and not goal.available(_obs(env, 1, 1.0))
    with pytest.raises(ConfigError, match="subgoal_initiation"):
        DiscoveryConfig(subgoal_initiation="door")


@pytest.mark.parametrize("subgoal", ["approach", "cluster", "unreachable"])
def test_the_room_filter_keeps_one_macro_per_room(subgoal):
    """``filter = "room"``: the first subgoal found in a room gets a macro, later ones there do
    not (far enough apart that the paper's filter would take them), another room's does."""
    _, agent = warmed_agent(filter="room", subgoal=subgoal)
    assert agent.kmeans.n >= 3
    first = MacroProposal(0, _centre(agent, 1, 3.0), 1.0, 0.01, 0)
    assert agent.filter_macro(first)
    agent.create_new_macro(first)
    assert agent.macros[0].extra["room"] == 1
    same_room = MacroProposal(1, _centre(agent, 1, 8.0), 1.0, 0.01, 0)
    other_room = MacroProposal(2, _centre(agent, 0, 8.0), 1.0, 0.01, 0)
    assert not agent.filter_macro(same_room)
    assert agent.filter_macro(other_room)
    _, paper = warmed_agent(filter="paper", subgoal=subgoal)
    paper.create_new_macro(first)
    assert paper.filter_macro(same_room)  # the paper's filter alone would take it


def test_the_room_filter_in_a_run_creates_at_most_one_macro_per_room():
    env = ap.ForagingEnv("two_rooms", backend="analytic")
    agent = AcquireMacrosAgent(
        env.scenario, env.observation_names, 13, discovery=DiscoveryConfig(filter="room", k=3)
    )
    ap.run_agent(env, agent, 40_000, seed=3)
    rooms = [rec.extra["room"] for rec in agent.macros]
    assert rooms and len(rooms) == len(set(rooms)) <= env.scenario.n_rooms


def test_band_macros_can_be_limited_to_the_other_rooms():
    """``outside``: a macro that enters its subgoal's room starts only outside that room."""
    env, agent = make_agent(subgoal="approach", subgoal_initiation="outside")
    agent.create_new_macro(MacroProposal(7, _centre(agent, 1, 3.0), 1.0, 0.01, 0))
    (goal,) = agent.bank.subgoals
    assert goal.available(_obs(env, 0, 1.0)) and goal.available(_obs(env, 0, 8.0))
    assert not goal.available(_obs(env, 1, 8.0))  # in its room, away from the door
    assert goal.reached(_obs(env, 1, 1.0)) and not goal.reached(_obs(env, 0, 1.0))


def test_a_band_initiation_needs_a_room():
    with pytest.raises(ConfigError, match="initiation"):
        ap.BandSubgoal("x", 0, 0.0, 1.0, initiation="room")
    with pytest.raises(ConfigError, match="initiation"):
        ap.BandSubgoal("x", 0, 0.0, 1.0, room_index=1, room=0, initiation="inside")


@pytest.mark.parametrize(("order", "created"), [("support", 1), ("nearest", 3)])
def test_the_candidate_order_picks_a_rooms_one_macro(order, created):
    """With the ``room`` filter the first candidate of a room gets its macro: the most supported
    one (``support``) or the one whose centre is nearest the door (``nearest``)."""
    _, agent = warmed_agent(filter="room", candidate_order=order)
    assert agent.kmeans.n >= 4
    for g, room, d in ((1, 1, 4.0), (2, 0, 0.5), (3, 1, 1.0)):  # 2: nearest, the other room
        agent.kmeans._centres[g] = _centre(agent, room, d)
    rng = np.random.default_rng(0)
    # cluster 1 is in all ten trajectories, 3 and 2 in nine: support order 1, then 2 and 3
    ts = [
        np.concatenate([[50] * 10, rng.permutation([1, 3, 2] if i else [1]), [51] * 10])
        for i in range(10)
    ]
    assert feed(agent, ts)
    by_room = {m.extra["room"]: m.extra["cluster"] for m in agent.macros}
    assert by_room == {1: created, 0: 2}


def test_the_nearest_order_needs_the_door_distance():
    """Like a band subgoal, the ``nearest`` order reads the door distance of cluster centres."""
    names = ("sonar_0", "door_bearing", "room")
    cidx, cweight = np.arange(3), np.array([1.0, 1.0, 10.0])
    paper = DiscoveryConfig(subgoal="cluster", candidate_order="support")
    assert _band_positions(names, cidx, cweight, paper) == (-1, -1, -1)
    for field, d in (
        ("candidate_order", DiscoveryConfig(subgoal="cluster", candidate_order="nearest")),
        ("subgoal", DiscoveryConfig(subgoal="doorway")),
    ):
        with pytest.raises(ConfigError, match=field):
            _band_positions(names, cidx, cweight, d)
