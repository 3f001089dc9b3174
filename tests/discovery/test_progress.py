"""Progress subgoals (``subgoal = "progress"``) on constructed trajectories whose answer is known."""

from __future__ import annotations

import math

import numpy as np
import pytest

import acquire_pymunk as ap
from acquire_pymunk import ConfigError
from acquire_pymunk.discovery import AcquireMacrosAgent, DiscoveryConfig
from acquire_pymunk.discovery.progress import Progress, progress_of, room_cover
from acquire_pymunk.learning.subgoals import BandSubgoal
from acquire_pymunk.scenario import n_room_scenario
from acquire_pymunk.task import SensorBlock, observation_layout

# a clustering vector of three entries and the room: entry 0 falls along every trajectory,
# entry 1 rises in some and falls in others, entry 2 rises everywhere but turns with the robot
RANGES = np.array([10.0, 10.0, 10.0, 1.0])
ROOM = 3


def world(rng, n=10):
    """Cluster 0 at the middle of every entry; trajectory k passes ``b_k``, 0, ``a_k``: entry 0
    is higher before and lower after, entry 2 the reverse, entry 1 either way at random."""
    c = np.full((1 + 2 * n, 4), 5.0)
    c[:, ROOM] = 0.0
    step = rng.uniform(1.0, 2.0, size=(n, 2))
    c[1::2, 0], c[2::2, 0] = 5.0 + step[:, 0], 5.0 - step[:, 1]
    c[1::2, 2], c[2::2, 2] = 5.0 - step[:, 0], 5.0 + step[:, 1]
    c[1:, 1] = 5.0 + rng.uniform(-3.0, 3.0, size=2 * n)
    return c


def paths(n):
    """Trajectory k: its own place before cluster 0, cluster 0, its own place after."""
    return [np.repeat(np.array([1 + 2 * k, 0, 2 + 2 * k]), 3) for k in range(n)]


def test_the_entry_all_trajectories_progress_along_is_chosen_with_its_direction():
    c = world(np.random.default_rng(0))
    every = np.ones(4, dtype=bool)
    found = progress_of(0, paths(10), c, RANGES, ROOM, every)
    assert found is not None and found.agreement == 1.0
    assert found.position in (0, 2)  # entry 1 moves every which way: it drops out
    still = np.array([True, True, False, True])  # entry 2 turns with the robot
    found = progress_of(0, paths(10), c, RANGES, ROOM, still)
    assert (found.position, found.direction, found.way) == (0, -1, "down")
    low, high = found.band(c[0, 0], 0.5)
    assert low == -math.inf and high == 5.5
    rising = progress_of(0, paths(10), c, RANGES, ROOM, np.array([False, True, True, True]))
    assert (rising.position, rising.direction) == (2, 1)
    assert rising.band(5.0, 0.5) == (4.5, math.inf)


def test_no_progress_without_two_trajectories_or_places_in_the_room():
    c = world(np.random.default_rng(1))
    every = np.ones(4, dtype=bool)
    assert progress_of(0, paths(1), c, RANGES, ROOM, every) is None
    assert progress_of(len(c), paths(10), np.vstack([c, c]), RANGES, ROOM, every) is None
    other = c.copy()
    other[2::2, ROOM] = 1.0  # after the cluster the trajectories are in another room
    assert progress_of(0, paths(10), other, RANGES, ROOM, every) is None


def test_disagreeing_trajectories_give_no_subgoal():
    c = world(np.random.default_rng(2))
    back = [t[::-1] for t in paths(5)]
    assert progress_of(0, paths(5) + back, c, RANGES, ROOM, np.ones(4, dtype=bool)) is None


def test_the_sensors_declare_which_entries_turn_with_the_robot():
    layout = observation_layout(ap.load_scenario("two_rooms"))
    turning = {n for n, t in zip(layout.names, layout.turns, strict=True) if t}
    assert {"door_distance", "room", "food_distance", "speed"}.isdisjoint(turning)
    assert {"sonar_0", "door_bearing", "food_bearing", "food_slice_3"} <= turning
    with pytest.raises(ConfigError, match="turns"):
        SensorBlock("pair", ("a", "b"), (0.0, 0.0), (1.0, 1.0), turns=(True,))


def test_an_agent_builds_its_progress_band_from_its_own_trajectories(tmp_path):
    env = ap.ForagingEnv("two_rooms", backend="analytic")
    d = DiscoveryConfig(subgoal="progress", candidate_order="support")
    agent = AcquireMacrosAgent(env.scenario, env.observation_names, 13, discovery=d)
    ap.run_agent(env, agent, 40_000, seed=5)
    assert agent.n_macros >= 1
    for m in range(agent.n_macros):
        sg = agent.bank.subgoals[m]
        assert isinstance(sg, BandSubgoal) and sg.name.startswith(
            ("progress-door_distance-down-", "progress-door_distance-up-")
        )
        assert not env.observation_names[sg.value_index].startswith("sonar")
    ap.save_agent(agent, tmp_path / "a.npz")
    assert ap.load_agent(tmp_path / "a.npz")._progress == agent._progress
    with pytest.raises(TypeError, match="progress_entries"):  # measured no gain: it left
        DiscoveryConfig(subgoal="progress", progress_entries="any")


def test_a_band_most_of_the_room_already_satisfies_is_no_bottleneck():
    # one room, entry 0 from 0 to 9, most visits at low values; by hand: 120 of 155 visits
    c = np.zeros((10, 4))
    c[:, 0] = np.arange(10.0)
    counts = np.array([50, 40, 30, 5, 5, 5, 5, 5, 5, 5])
    down = Progress(0, -1, 1.0, -0.1)
    assert room_cover(down, 2, c, counts, ROOM, 0.5) == pytest.approx(120 / 155)
    assert room_cover(down.reversed(), 2, c, counts, ROOM, 0.5) == pytest.approx(65 / 155)
    other = c.copy()
    other[5:, ROOM] = 1.0  # visits in another room do not count
    assert room_cover(down.reversed(), 2, other, counts, ROOM, 0.5) == pytest.approx(40 / 130)
    # a band of every room counts the visits of every room where its entry sees something:
    # cluster 9 reads 9.0, the entry's "nothing there", so its 5 visits drop out (by hand:
    # "entry <= 2.5" holds for clusters 0-2, 120 of 150 visits; "entry >= 1.5" for 2-8, 60)
    assert room_cover(down, 2, other, counts, ROOM, 0.5, sensed=9.0) == pytest.approx(120 / 150)
    up = down.reversed()
    assert room_cover(up, 2, other, counts, ROOM, 0.5, sensed=9.0) == pytest.approx(60 / 150)


def test_a_meet_band_puts_its_edge_where_the_trajectories_go():
    # trajectory k comes in by the east doorway (entry 1, its distance, is 1 + k/10 before
    # cluster 0) and leaves by the west one (entry 0: from 6 + k before to 0.5 after) or the
    # north one: entry 0 falls to one value in all of them, entry 1 rises to many
    from acquire_pymunk.discovery.progress import progress_candidates

    n = 6
    c = np.zeros((1 + 2 * n, 4))
    c[0, :2] = [4.0, 4.0]
    for k in range(n):
        c[1 + 2 * k, :2] = [6.0 + k / 2, 1.0 + k / 10]  # before: spread out on 0, close on 1
        c[2 + 2 * k, :2] = [0.5, 6.0 + k]  # after: one value on 0, spread out on 1
    every = np.array([True, True, False, True])
    both = progress_candidates(0, paths(n), c, RANGES, ROOM, every)
    assert sorted((p.position, p.direction) for p in both) == [(0, -1), (1, 1)]
    met = [p for p in both if p.position == 0]
    # "meet": the band's edge where the trajectories go, not at the cluster (4.0)
    (at,) = [p for p in progress_candidates(0, paths(n), c, RANGES, ROOM, every, meet=True)
             if p.position == 0]  # fmt: skip
    assert at.at == 0.5 and at.reversed().at == 0.5 and met[0].at is None
    counts = np.ones(len(c))
    # by hand: "entry 0 <= 0.5 + 0.25" holds for the six after-places (of 13), "<= 4.25" for 7
    assert room_cover(at, 0, c, counts, ROOM, 0.25) == pytest.approx(6 / 13)
    assert room_cover(met[0], 0, c, counts, ROOM, 0.25) == pytest.approx(7 / 13)
    with pytest.raises(ConfigError, match="progress_band"):
        DiscoveryConfig(progress_band="exit")


def test_a_meet_band_is_built_at_the_trajectories_place_and_the_control_at_its_own():
    from acquire_pymunk.discovery.subgoals import MacroProposal

    env = ap.ForagingEnv("two_rooms", backend="analytic")
    names = env.observation_names
    d = DiscoveryConfig(subgoal="progress", candidate_order="support", progress_band="meet")
    agent = AcquireMacrosAgent(env.scenario, names, 13, discovery=d)
    vector = np.zeros(agent.kmeans.centres.shape[1])
    door = 5  # door_distance in the paper's clustering vector
    vector[door] = 4.0
    g = agent.kmeans.observe(vector)
    agent._progress[g] = Progress(door, -1, 1.0, -0.1, at=1.0)
    sg = agent._subgoal_of(MacroProposal(g, agent.kmeans.centres[g].copy(), 1.0, 0.01, 0))
    r = d.subgoal_radius_scale * math.sqrt(d.cluster_threshold)
    assert names[sg.value_index] == "door_distance" and sg.high == pytest.approx(1.0 + r)
    vector[0] = 20.0  # a second cluster, far away, as the control's draw
    h = agent.kmeans.observe(vector)
    agent._control = np.random.default_rng(0)
    while (drawn := agent._random_cluster(g)) != h:
        pass
    assert agent._progress[drawn].at is None  # the control's band is at its own cluster's value


def test_toward_the_exit_the_direction_points_to_where_trajectories_leave_the_room():
    # entry 0 is the distance to the room's exit: trajectories come from d = 2, pass cluster 1
    # (d = 3), wander away (cluster 2, d = 6), come back to the exit (cluster 3, d = 0.5), leave
    c = np.zeros((5, 4))
    c[:, 0] = [2.0, 3.0, 6.0, 0.5, 1.0]
    c[4, ROOM] = 1.0  # cluster 4 is in the next room
    trips = [np.repeat(np.array([0, 1, 2, 3, 4]), 2) for _ in range(5)]
    every = np.array([True, False, False, True])
    nxt = progress_of(1, trips, c, RANGES, ROOM, every)
    assert (nxt.position, nxt.direction) == (0, 1)  # 2 before, 6 and 0.5 after: rising
    assert progress_of(2, trips, c, RANGES, ROOM, every).direction == -1  # 2.5 before, 0.5 after
    out = progress_of(1, trips, c, RANGES, ROOM, every, toward="exit")
    assert (out.position, out.direction) == (0, -1)
    stay = [t[:-2] for t in trips]  # trajectories that end in the room say nothing of its exit
    assert progress_of(1, stay, c, RANGES, ROOM, every, toward="exit") is None
    assert progress_of(1, stay, c, RANGES, ROOM, every) is not None


def test_side_clustering_adds_each_sides_door_distance_and_needs_the_sensors():
    from acquire_pymunk.discovery.kmeans import clustering_variables
    from acquire_pymunk.scenario import SensorSpec

    plain = ap.ForagingEnv(n_room_scenario(4, layout="grid")).observation_names
    assert clustering_variables(plain) == (
        "sonar_0", "sonar_30", "sonar_-30", "sonar_-135", "sonar_135", "door_distance",
        "door_bearing", "room",
    )  # fmt: skip
    with pytest.raises(ConfigError, match="door_sides"):
        clustering_variables(plain, "sides")
    with pytest.raises(ConfigError, match="clustering"):
        DiscoveryConfig(clustering="all")
    s = n_room_scenario(4, layout="grid").replace(sensors=SensorSpec(door_sides=True))
    env = ap.ForagingEnv(s, backend="analytic")
    names = env.observation_names
    assert clustering_variables(names, "sides")[-4:] == (
        "door_east_distance", "door_north_distance", "door_west_distance", "door_south_distance",
    )  # fmt: skip
    d = DiscoveryConfig(subgoal="progress", progress_toward="exit", clustering="sides")
    agent = AcquireMacrosAgent(s, names, 13, discovery=d)
    assert agent.kmeans.centres.shape[1] == 12
    ap.run_agent(env, agent, 20_000, seed=1)
    for m in range(agent.n_macros):  # bands on heading-free entries only, side doors allowed
        entry = names[agent.bank.subgoals[m].value_index]
        assert entry in ("door_distance", *clustering_variables(names, "sides")[-4:])


def test_only_the_most_consistent_entry_is_a_candidate_and_only_as_a_bottleneck():
    # a room with doorways west and east: entry 0 is the nearest doorway's distance, entry 1
    # the east doorway's. The trajectories pass cluster 1 and leave by the east doorway
    # (cluster 2); the robot is most often near the west doorway (cluster 3)
    from acquire_pymunk.discovery.progress import choose_progress, progress_candidates

    c = np.zeros((5, 4))
    c[:, 0] = [6.0, 4.0, 0.5, 0.8, 1.0]  # nearest doorway: falls on the way out, and it is
    c[:, 1] = [6.0, 4.0, 0.5, 9.5, 1.0]  # low near the west doorway too; east: only there
    c[4, ROOM] = 1.0  # cluster 4 is in the next room
    trips = [np.repeat(np.array([0, 1, 2, 4]), 2) for _ in range(5)]
    counts = np.array([20, 10, 5, 60, 5])
    eligible = np.array([True, True, False, True])
    found = progress_candidates(1, trips, c, RANGES, ROOM, eligible, toward="exit")
    assert [(p.position, p.direction) for p in found] == [(0, -1), (1, -1)]  # a tie: in order
    # by hand, the band "entry <= 4.5": entry 0 holds for clusters 1, 2, 3 (75 of 95 visits in
    # the room), entry 1 for clusters 1 and 2 (15 of 95)
    assert room_cover(found[0], 1, c, counts, ROOM, 0.5) == pytest.approx(75 / 95)
    assert room_cover(found[1], 1, c, counts, ROOM, 0.5) == pytest.approx(15 / 95)
    assert choose_progress(found, 1, c, counts, ROOM, 0.5) is None  # the first: no bottleneck
    assert choose_progress(found[1:], 1, c, counts, ROOM, 0.5) == found[1]


@pytest.mark.parametrize(
    "name,kept", [("band", [True, True, False]), ("room", [True, False, False])]
)
def test_the_band_filter_keeps_a_macro_per_room_and_band(name, kept):
    from acquire_pymunk.discovery.subgoals import MacroProposal
    from acquire_pymunk.scenario import SensorSpec

    s = n_room_scenario(4, layout="grid").replace(sensors=SensorSpec(door_sides=True))
    names = ap.ForagingEnv(s).observation_names
    d = DiscoveryConfig(subgoal="progress", clustering="sides", filter=name,
                        candidate_order="support")  # fmt: skip
    agent = AcquireMacrosAgent(s, names, 13, discovery=d)
    east, north = 8, 9  # door_east_distance, door_north_distance in the clustering vector
    out = []
    for k, (entry, way) in enumerate([(east, -1), (north, -1), (east, -1)]):
        vector = np.zeros(12)
        vector[0] = 10.0 * k  # three clusters of room A, far apart
        g = agent.kmeans.observe(vector)
        agent._progress[g] = Progress(entry, way, 1.0, -0.1)
        proposal = MacroProposal(g, agent.kmeans.centres[g].copy(), 1.0, 0.01, 0)
        out.append(agent.filter_macro(proposal))
        if out[-1]:
            agent.create_new_macro(proposal)
    assert out == kept
    assert [m.extra["band"] for m in agent.macros][:1] == [[0, east, -1]]


def test_bands_of_any_room_hold_everywhere_start_where_sensed_and_are_kept_per_entry():
    from acquire_pymunk.discovery.subgoals import MacroProposal
    from acquire_pymunk.scenario import SensorSpec

    s = n_room_scenario(4, layout="grid").replace(sensors=SensorSpec(door_sides=True))
    names = ap.ForagingEnv(s).observation_names
    with pytest.raises(ConfigError, match="subgoal_rooms"):
        DiscoveryConfig(subgoal="approach", subgoal_rooms="any")
    with pytest.raises(ConfigError, match="subgoal_initiation"):
        DiscoveryConfig(subgoal="progress", subgoal_rooms="any", subgoal_initiation="room")
    with pytest.raises(ConfigError, match="subgoal_rooms"):
        DiscoveryConfig(subgoal="progress", subgoal_rooms="all")
    d = DiscoveryConfig(subgoal="progress", clustering="sides", filter="band",
                        candidate_order="support", subgoal_rooms="any",
                        subgoal_initiation="sensed")  # fmt: skip
    agent = AcquireMacrosAgent(s, names, 13, discovery=d)
    east = 8  # door_east_distance in the clustering vector
    out = []
    for k, room in enumerate([0, 2, 0]):  # an east band in room A, in room C, then A again
        vector = np.zeros(12)
        vector[0], vector[east] = 10.0 * k, 4.0
        vector[agent._room_pos] = room * d.room_weight
        g = agent.kmeans.observe(vector)
        agent._progress[g] = Progress(east, -1, 1.0, -0.1)
        proposal = MacroProposal(g, agent.kmeans.centres[g].copy(), 1.0, 0.01, 0)
        out.append(agent.filter_macro(proposal))
        if out[-1]:
            agent.create_new_macro(proposal)
    assert out == [True, False, False]  # one macro per entry and direction, whatever the room
    sg = agent.bank.subgoals[0]
    assert sg.room_index == -1 and sg.initiation == "sensed" and sg.sensed == s.diagonal
    assert names[sg.value_index] == "door_east_distance"
    obs = np.zeros(len(names))
    obs[names.index("room")] = 3.0  # any room
    obs[sg.value_index] = 4.0
    assert sg.reached(obs)
    obs[sg.value_index] = 7.0
    assert sg.available(obs) and not sg.reached(obs)
    obs[sg.value_index] = s.diagonal  # no doorway on that side
    assert not sg.available(obs)


def test_compass_clustering_is_of_places_and_needs_the_compass():
    from acquire_pymunk.discovery.kmeans import clustering_variables
    from acquire_pymunk.scenario import SensorSpec

    plain = ap.load_scenario("gaps")
    with pytest.raises(ConfigError, match=r"sensors\.compass = true"):
        clustering_variables(ap.ForagingEnv(plain).observation_names, "compass")
    s = plain.replace(sensors=SensorSpec(compass=True))
    names = ap.ForagingEnv(s).observation_names
    variables = clustering_variables(names, "compass")
    assert variables == (
        "range_east", "range_north", "range_west", "range_south", "door_distance", "room"
    )  # fmt: skip
    layout = observation_layout(s)
    cidx = [names.index(v) for v in variables]
    assert not layout.turns[cidx].any()  # none turns with the robot ...
    env = ap.ForagingEnv(s)
    seen = []
    for theta in (0.0, 2.0, 4.0):  # ... so a place is one cluster vector whatever the heading
        obs, _ = env.reset(seed=0, options={"state": {"x": 8.25, "y": 7.5, "theta": theta}})
        seen.append(obs[cidx])
    np.testing.assert_array_equal(seen[0], seen[1])
    np.testing.assert_array_equal(seen[0], seen[2])
    agent = AcquireMacrosAgent(s, names, 13, discovery=DiscoveryConfig(
        subgoal="cluster", candidate_order="support", clustering="compass"))  # fmt: skip
    assert agent.kmeans.centres.shape[1] == 6


def entering(n_in, n=10):
    """``world``'s clusters with room A (0) for cluster 0 and the places after it, and each
    trajectory's place before it in room B (1) for the first ``n_in`` trajectories."""
    c = world(np.random.default_rng(3), n)
    c[1 : 1 + 2 * n_in : 2, ROOM] = 1.0
    return c


def test_trajectories_that_came_from_another_room_agree_on_the_room():
    from acquire_pymunk.discovery.progress import progress_candidates, room_entry_of

    every = np.ones(4, dtype=bool)
    c = entering(8)  # 8 of 10 came in from room B: the agreement asked for, 0.8
    assert room_entry_of(0, paths(10), c, ROOM) == Progress(ROOM, 1, 0.8, 1.0)
    assert room_entry_of(0, paths(10), entering(7), ROOM) is None
    assert room_entry_of(0, paths(10), entering(10), ROOM, min_agreement=1.0).agreement == 1.0
    assert room_entry_of(0, paths(1), entering(10), ROOM) is None  # two trajectories at least
    # a trajectory that starts in cluster 0 has no place before it and says nothing
    first = [np.repeat(np.array([0, 2 + 2 * k]), 3) for k in range(10)]
    assert room_entry_of(0, first, entering(10), ROOM) is None
    # the room comes first (a step of its whole range), then the in-room entries, and only when
    # asked for; those are read from the trajectories with a place in room A before cluster 0
    # (2 of 10 here, 1 with 9 entering: too few, so none)
    within = progress_candidates(0, paths(10), c, RANGES, ROOM, every)
    both = progress_candidates(0, paths(10), c, RANGES, ROOM, every, room_entry=True)
    assert both[0] == Progress(ROOM, 1, 0.8, 1.0) and both[1:] == within
    assert progress_candidates(0, paths(10), entering(9), RANGES, ROOM, every) == []


def row_of_rooms():
    """Four rooms in a row, A B C D (0-3), one cluster each, its index its room's."""
    c = np.zeros((4, 4))
    c[:, ROOM] = [0, 1, 2, 3]
    return c


def test_a_room_is_a_subgoal_only_where_the_robot_spends_at_most_half_its_visits():
    # clusters 0-2 in room A (60 + 30 + 10 visits), 3-4 in room B (50 + 50): by hand A holds
    # 100 of 200 visits, B 100; with 150 in B, A holds 100 of 250
    c = np.zeros((5, 4))
    c[3:, ROOM] = 1.0
    room = Progress(ROOM, 1, 1.0, 1.0)
    counts = np.array([60, 30, 10, 50, 50])
    assert room_cover(room, 1, c, counts, ROOM, 0.5) == pytest.approx(0.5)
    counts[3] = 100
    assert room_cover(room, 1, c, counts, ROOM, 0.5) == pytest.approx(100 / 250)
    assert room_cover(room.reversed(), 1, c, counts, ROOM, 0.5) == pytest.approx(150 / 250)
    assert room_cover(room, 4, c, counts, ROOM, 0.5) == pytest.approx(150 / 250)


def test_a_room_subgoal_holds_anywhere_in_the_room_and_starts_outside_it():
    from acquire_pymunk.discovery.subgoals import MacroProposal

    env = ap.ForagingEnv("four_rooms", backend="analytic")
    names = env.observation_names
    d = DiscoveryConfig(subgoal="progress", candidate_order="support", progress_room="entered")
    agent = AcquireMacrosAgent(env.scenario, names, 13, discovery=d)
    vector = np.zeros(agent.kmeans.centres.shape[1])
    vector[agent._room_pos] = 2 * d.room_weight  # a cluster of room C
    g = agent.kmeans.observe(vector)
    agent._progress[g] = Progress(agent._room_pos, 1, 1.0, 1.0)
    proposal = MacroProposal(g, agent.kmeans.centres[g].copy(), 1.0, 0.01, 0)
    assert agent.filter_macro(proposal)
    agent.create_new_macro(proposal)
    sg = agent.bank.subgoals[0]
    assert sg.name == f"progress-room-enter-{g}" and sg.initiation == "outside"
    assert agent.macros[0].extra["band"] == [2, agent._room_pos, 1]
    obs = np.zeros(len(names))
    for room, door in [(2, 0.1), (2, 30.0)]:  # anywhere in room C: at its doorway, far from it
        obs[names.index("room")], obs[names.index("door_distance")] = room, door
        assert sg.reached(obs) and not sg.available(obs)
    obs[names.index("room")] = 1  # outside it: it may start
    assert sg.available(obs) and not sg.reached(obs)
    with pytest.raises(ConfigError, match="progress_room"):
        DiscoveryConfig(subgoal="approach", progress_room="entered")
    with pytest.raises(ConfigError, match="progress_room"):
        DiscoveryConfig(subgoal="progress", subgoal_rooms="any", subgoal_initiation="anywhere",
                        progress_room="entered")  # fmt: skip
    with pytest.raises(ConfigError, match="progress_room"):
        DiscoveryConfig(subgoal="progress", progress_room="always")


def test_the_room_switches_that_made_no_difference_are_gone():
    """A dead end read from the data (``progress_room = "onward"``) and a macro into a room
    started only in its neighbours (``progress_room_start``) measured level with their random
    controls: they left (discovery.md, "tried, no gain")."""
    with pytest.raises(ConfigError, match="progress_room"):
        DiscoveryConfig(subgoal="progress", progress_room="onward")
    with pytest.raises(TypeError, match="progress_room_start"):
        DiscoveryConfig(subgoal="progress", progress_room="entered", progress_room_start="outside")
    with pytest.raises(ConfigError, match="subgoal_initiation"):
        DiscoveryConfig(subgoal_initiation="rooms")
