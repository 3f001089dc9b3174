"""Sensors, food and reward, checked against answers computed by hand at chosen poses (docs/design.md)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from acquire_pymunk import ConfigError, ForagingEnv, load_scenario
from acquire_pymunk.task import observation_names, wrap_bearing

PI = math.pi


def place(backend, x, y, theta=0.0, food=(5.0, 5.0), scenario="two_rooms"):
    env = ForagingEnv(scenario, backend=backend)
    obs, info = env.reset(seed=0, options={"state": {"x": x, "y": y, "theta": theta}, "food": food})
    return env, dict(zip(env.observation_names, obs, strict=True)), info


def test_names_are_the_spec_order(two_rooms):
    assert observation_names(two_rooms) == (
        "sonar_0", "sonar_30", "sonar_-30", "sonar_-135", "sonar_135",
        "door_distance", "door_bearing",
        "food_visible", "food_distance", "food_bearing",
        *(f"food_slice_{k}" for k in range(8)),
        "room", "food_eaten_in_room", "speed", "angular_velocity",
    )  # fmt: skip


def test_facing_a_corner(backend):
    # at (1, 1) facing the corner (0, 0): the forward sonar reaches the corner itself
    _, o, _ = place(backend, 1.0, 1.0, 5 * PI / 4)
    assert o["sonar_0"] == pytest.approx(math.sqrt(2), abs=1e-9)
    assert o["sonar_30"] == pytest.approx(1 / math.sin(math.radians(75)), abs=1e-9)
    assert o["sonar_-30"] == pytest.approx(1 / math.cos(math.radians(15)), abs=1e-9)
    assert o["sonar_-135"] == pytest.approx(9.0, abs=1e-9)  # straight up to y = 10
    assert o["sonar_135"] == pytest.approx(9.0, abs=1e-9)  # straight right to the wall x = 10


def test_in_the_doorway(backend):
    _, o, info = place(backend, 10.0, 5.0, PI / 2)
    assert info["room"] == 0  # started in A; on the shared wall the room stays A
    assert o["room"] == 0
    assert o["door_distance"] == 0.0
    assert o["door_bearing"] == 0.0
    # The forward ray runs along the jamb x = 10 itself: a wall collinear with a ray is not seen
    # (as with a ray a hair to either side of it), so it reads the top wall 5 ft away.
    assert o["sonar_0"] == pytest.approx(5.0, abs=1e-9)
    assert o["sonar_30"] == pytest.approx(5.0 / math.cos(PI / 6), abs=1e-9)  # into A, top wall
    assert o["sonar_-30"] == pytest.approx(5.0 / math.cos(PI / 6), abs=1e-9)  # into B, top wall
    _, o, _ = place(backend, 9.6, 5.0, PI / 2)  # the -30 ray crosses x = 10 at y = 5.69: open
    assert o["sonar_-30"] == pytest.approx(5.0 / math.sin(PI / 3), abs=1e-9)  # B's top wall
    _, o, _ = place(backend, 9.6, 6.0, PI / 2)  # ... and at y = 6.69 from here: the jamb
    assert o["sonar_-30"] == pytest.approx(0.4 / math.cos(PI / 3), abs=1e-9)


def test_door_sensor_in_front_and_to_the_right(backend):
    _, o, _ = place(backend, 7.0, 5.0, 0.0)
    assert o["door_distance"] == pytest.approx(3.0)
    assert o["door_bearing"] == pytest.approx(0.0, abs=1e-12)
    _, o, _ = place(backend, 7.0, 5.0, PI / 2)
    assert o["door_bearing"] == pytest.approx(-PI / 2, abs=1e-12)  # right is negative


def test_nearest_door_of_the_current_room_in_four_rooms(backend):
    # room A has doors at (10, 5) and (5, 10); from (7, 8) the upper one is nearer
    _, o, _ = place(backend, 7.0, 8.0, 0.0, scenario="four_rooms")
    assert o["door_distance"] == pytest.approx(math.hypot(2.0, 2.0))
    assert o["door_bearing"] == pytest.approx(math.atan2(2.0, -2.0))
    # from room D, the nearest of D's own doors, not A's
    _, o, _ = place(backend, 11.0, 11.0, 0.0, scenario="four_rooms")
    assert o["room"] == 3
    assert o["door_distance"] == pytest.approx(math.hypot(4.0, 1.0))  # (15, 10)


def test_food_just_inside_and_just_outside_the_range(backend):
    _, o, _ = place(backend, 1.0, 5.0, 0.0, food=(11.0, 5.0))  # exactly 10 ft: visible
    assert o["food_visible"] == 1.0
    assert o["food_distance"] == pytest.approx(10.0)
    assert o["food_bearing"] == 0.0
    assert o["food_slice_0"] == pytest.approx(0.0, abs=1e-12)  # 1 - 10/10
    _, o, _ = place(backend, 1.0, 5.0, 0.0, food=(10.9, 5.0))
    assert o["food_slice_0"] == pytest.approx(1 - 9.9 / 10)
    _, o, _ = place(backend, 1.0, 5.0, 0.0, food=(11.001, 5.0))  # just outside
    assert (o["food_visible"], o["food_distance"], o["food_bearing"]) == (0.0, 10.0, 0.0)
    assert all(o[f"food_slice_{k}"] == 0.0 for k in range(8))


def test_walls_do_not_hide_the_food(backend):
    _, o, _ = place(backend, 8.0, 1.0, 0.0, food=(12.0, 1.0))  # through the wall below the door
    assert o["food_visible"] == 1.0 and o["food_distance"] == pytest.approx(4.0)


@pytest.mark.parametrize("k", range(8))
def test_each_slice_boundary(backend, k):
    edge = k * PI / 4
    for offset, slice_k in ((1e-6, k), (-1e-6, (k - 1) % 8)):
        b = edge + offset
        _, o, _ = place(backend, 5.0, 5.0, 0.0, food=(5.0 + 3 * math.cos(b), 5.0 + 3 * math.sin(b)))
        slices = [o[f"food_slice_{j}"] for j in range(8)]
        assert slices[slice_k] == pytest.approx(0.7)
        assert sum(s > 0 for s in slices) == 1


@pytest.mark.parametrize("bearing,slice_k", [(0.0, 0), (PI / 2, 2), (PI, 4), (-PI / 2, 6)])
def test_slices_on_exact_axes(backend, bearing, slice_k):
    food = (5.0 + 2.5 * round(math.cos(bearing)), 5.0 + 2.5 * round(math.sin(bearing)))
    _, o, _ = place(backend, 5.0, 5.0, 0.0, food=food)
    assert o[f"food_slice_{slice_k}"] == pytest.approx(0.75)


def test_bearings_on_both_sides_of_pi(backend):
    # facing +x; food behind, a little to the left (bearing just under π) and to the right
    _, left, _ = place(backend, 5.0, 5.0, 0.0, food=(2.0, 5.01))
    _, right, _ = place(backend, 5.0, 5.0, 0.0, food=(2.0, 4.99))
    assert left["food_bearing"] == pytest.approx(PI - math.atan2(0.01, 3.0))
    assert right["food_bearing"] == pytest.approx(-PI + math.atan2(0.01, 3.0))
    assert left["food_slice_3"] > 0 and right["food_slice_4"] > 0
    # heading just below 2π: the food straight ahead along +x still has bearing ~0
    _, o, _ = place(backend, 5.0, 5.0, 2 * PI - 1e-3, food=(8.0, 5.0))
    assert o["food_bearing"] == pytest.approx(1e-3)


def test_wrap_bearing_edges():
    assert wrap_bearing(PI) == PI and wrap_bearing(-PI) == PI
    assert wrap_bearing(2 * PI + 0.5) == pytest.approx(0.5)
    assert wrap_bearing(-0.5) == -0.5


def test_eating_rewards_and_moves_the_food_to_the_other_room(backend):
    env, o, _ = place(backend, 5.0, 3.2, PI / 2)  # 1.8 ft below the food at (5, 5)
    assert o["food_eaten_in_room"] == 0.0
    obs, reward, terminated, truncated, info = env.step(0)
    assert (reward, info["ate"], terminated, truncated) == (1.0, True, False, False)
    assert info["food"] == (15.0, 5.0)
    after = dict(zip(env.observation_names, obs, strict=True))
    assert after["food_eaten_in_room"] == 1.0
    assert after["food_visible"] == 0.0  # (15, 5) is hypot(10, 1.8) = 10.16 ft away
    _, reward, _, _, info = env.step(0)
    assert reward == 0.0 and not info["ate"]


def test_food_at_eat_radius_is_eaten_and_just_beyond_is_not(backend):
    env, _, _ = place(backend, 5.0, 3.0, PI / 2)  # exactly 2 ft
    assert env.step(0)[1] == 1.0
    env, _, _ = place(backend, 5.0, 2.999, PI / 2)
    assert env.step(0)[1] == 0.0


def test_respawn_in_four_rooms_is_seeded_and_avoids_the_robots_room():
    rooms = []
    for seed in range(40):
        env = ForagingEnv("four_rooms", backend="analytic")
        env.reset(seed=seed, options={"state": {"x": 5.0, "y": 3.5, "theta": PI / 2}})
        _, _, _, _, info = env.step(0)
        assert info["ate"]
        rooms.append(env.scenario.room_at(*info["food"]))
    assert 0 not in rooms and set(rooms) == {1, 2, 3}
    again = ForagingEnv("four_rooms", backend="pymunk")
    again.reset(seed=7, options={"state": {"x": 5.0, "y": 3.5, "theta": PI / 2}})
    assert again.scenario.room_at(*again.step(0)[4]["food"]) == rooms[7]


def test_food_reappears_only_in_the_food_rooms_the_scenario_names(backend):
    import dataclasses
    import tomllib

    from acquire_pymunk.scenario import load_scenario, scenario_from_dict, scenario_to_toml

    s = load_scenario("four_rooms")
    s = s.replace(food=dataclasses.replace(s.food, rooms=("A", "D")))  # B and C hold none
    assert scenario_from_dict(tomllib.loads(scenario_to_toml(s))).food.rooms == ("A", "D")
    assert "rooms" not in scenario_to_toml(load_scenario("four_rooms")).split("[food]")[1]
    env = ForagingEnv(s, backend=backend)
    for seed in range(10):  # eating in A, the food goes to D, the one food room left
        env.reset(seed=seed, options={"state": {"x": 5.0, "y": 3.5, "theta": PI / 2}})
        _, _, _, _, info = env.step(0)
        assert info["ate"] and env.scenario.room_at(*info["food"]) == 3


def test_random_point_respawn_stays_inside_the_target_room(two_rooms):
    from acquire_pymunk.scenario import FoodSpec, RespawnRule

    s = two_rooms.replace(food=FoodSpec(respawn=RespawnRule.RANDOM_POINT))
    env = ForagingEnv(s, backend="analytic")
    seen = set()
    for seed in range(20):
        env.reset(seed=seed, options={"state": {"x": 5.0, "y": 3.5, "theta": 0.0}})
        fx, fy = env.step(0)[4]["food"]
        assert 11.0 <= fx <= 19.0 and 1.0 <= fy <= 9.0
        seen.add((fx, fy))
    assert len(seen) == 20


def test_observation_stays_within_its_bounds_on_long_rollouts(backend, scenario_name):
    env = ForagingEnv(scenario_name, backend=backend)
    obs, _ = env.reset(seed=1)
    rng = np.random.default_rng(1)
    low, high = env.observation_space.low, env.observation_space.high
    probs = np.array([1] * 4 + [3] * 3 + [1] * 6) / 19  # roam: forward accelerations x3
    for a in rng.choice(13, size=3000, p=probs):
        obs, *_ = env.step(a)
        assert np.all(obs >= low) and np.all(obs <= high)


def _grid_with_sides(sides=True):
    from acquire_pymunk.scenario import SensorSpec, n_room_scenario

    return n_room_scenario(9, layout="grid").replace(sensors=SensorSpec(door_sides=sides))


def test_side_sensors_tell_the_doors_of_a_room_apart(backend):
    # the middle room of the 3 x 3 grid spans [10, 20]^2, a door centred in each wall
    s = _grid_with_sides()
    _, o, _ = place(backend, 12.0, 15.0, 0.0, food=(25.0, 25.0), scenario=s)
    assert o["room"] == 4
    assert o["door_east_distance"] == pytest.approx(8.0)
    assert o["door_east_bearing"] == pytest.approx(0.0, abs=1e-12)
    assert o["door_west_distance"] == pytest.approx(2.0)
    assert o["door_west_bearing"] == pytest.approx(PI)
    assert o["door_north_distance"] == pytest.approx(math.hypot(3.0, 5.0))
    assert o["door_north_bearing"] == pytest.approx(math.atan2(5.0, 3.0))
    assert o["door_south_bearing"] == pytest.approx(math.atan2(-5.0, 3.0))
    assert o["door_distance"] == pytest.approx(2.0)  # the nearest, as without side sensors


def test_a_side_without_a_door_reads_the_diagonal(backend):
    s = _grid_with_sides()
    _, o, _ = place(backend, 5.0, 5.0, PI / 2, food=(25.0, 25.0), scenario=s)
    assert o["room"] == 0  # the corner room: doors east and north only
    for side in ("west", "south"):
        assert o[f"door_{side}_distance"] == s.diagonal
        assert o[f"door_{side}_bearing"] == 0.0
    assert o["door_north_bearing"] == pytest.approx(0.0, abs=1e-12)
    assert o["door_east_bearing"] == pytest.approx(-PI / 2)


def test_side_sensors_come_last_and_change_no_other_entry(backend):
    plain, sides = (ForagingEnv(_grid_with_sides(f), backend=backend) for f in (False, True))
    n = len(plain.observation_names)
    assert sides.observation_names[:n] == plain.observation_names
    assert sides.observation_names[n:] == tuple(
        f"door_{s}_{q}" for s in ("east", "north", "west", "south") for q in ("distance", "bearing")
    )
    a, _ = plain.reset(seed=3)
    b, _ = sides.reset(seed=3)
    rng = np.random.default_rng(3)
    low, high = sides.observation_space.low, sides.observation_space.high
    for action in rng.choice(13, size=2000, p=np.array([1] * 4 + [3] * 3 + [1] * 6) / 19):
        a, ra, *_ = plain.step(action)
        b, rb, *_ = sides.step(action)
        np.testing.assert_array_equal(a, b[:n])
        assert ra == rb and np.all(b >= low) and np.all(b <= high)


def _with_compass(name="gaps", compass=True):
    s = load_scenario(name)
    return s.replace(sensors=dataclasses.replace(s.sensors, compass=compass))


def test_the_compass_reads_the_walls_due_east_north_west_south(backend):
    s = _with_compass()
    for theta in (0.0, 1.0, 4.0):  # the ranges do not turn with the robot; the heading does
        _, o, _ = place(backend, 6.0, 3.0, theta, scenario=s)
        assert [o[f"range_{k}"] for k in ("east", "north", "west", "south")] == pytest.approx(
            [2.0, 7.0, 6.0, 3.0], abs=1e-12
        )  # A's barrier at x = 8, the hall's walls
        assert o["heading"] == theta
    _, o, _ = place(backend, 8.25, 7.5, PI, scenario=s)  # in A's gap, y in [6, 9]
    assert (o["range_north"], o["range_south"]) == pytest.approx((1.5, 1.5), abs=1e-12)
    assert o["range_east"] == pytest.approx(3.25, abs=1e-12)  # to B's barrier at x = 11.5


@pytest.mark.parametrize("compiled", [True, False])
def test_the_compass_comes_last_and_changes_no_other_entry(backend, compiled, monkeypatch):
    if not compiled:  # the Python path: the simulator's own step and ray casts
        monkeypatch.setattr("acquire_pymunk.task._backend_code", lambda sim: 2)
    plain, more = (ForagingEnv(_with_compass(compass=f), backend=backend) for f in (False, True))
    n = len(plain.observation_names)
    assert more.observation_names[n:] == (
        "range_east",
        "range_north",
        "range_west",
        "range_south",
        "heading",
    )
    a, _ = plain.reset(seed=3)
    b, _ = more.reset(seed=3)
    rng = np.random.default_rng(3)
    low, high = more.observation_space.low, more.observation_space.high
    sim = more.unwrapped.task.sim
    assert more.unwrapped.task.compiled == compiled
    for action in rng.choice(13, size=1500, p=np.array([1] * 4 + [3] * 3 + [1] * 6) / 19):
        a, ra, *_ = plain.step(action)
        b, rb, *_ = more.step(action)
        np.testing.assert_array_equal(a, b[:n])
        assert ra == rb and np.all(b >= low) and np.all(b <= high)
        want = sim.cast_rays(np.array([0.0, PI / 2, PI, 3 * PI / 2]), 30.0)
        np.testing.assert_array_equal(b[n : n + 4], want)  # the simulator's own ray casts
        assert b[n + 4] == sim.state.theta


def _remembering(name="three_rooms", came_from=True):
    s = load_scenario(name)
    return s.replace(sensors=dataclasses.replace(s.sensors, came_from=came_from))


@pytest.mark.parametrize("compiled", [True, False])
def test_came_from_is_the_room_before_this_one_and_changes_no_other_entry(
    backend, compiled, monkeypatch
):
    if not compiled:  # the Python path: the simulator's own step and ray casts
        monkeypatch.setattr("acquire_pymunk.task._backend_code", lambda sim: 2)
    plain, more = (ForagingEnv(_remembering(came_from=f), backend=backend) for f in (False, True))
    n = len(plain.observation_names)
    assert more.observation_names[n:] == ("came_from",)
    assert more.unwrapped.task.compiled == compiled
    a, _ = plain.reset(seed=4)
    b, _ = more.reset(seed=4)
    assert b[n] == b[plain.observation_names.index("room")]  # its start room, until it leaves
    rng, room = np.random.default_rng(4), int(b[n])
    came, moves = room, 0
    for action in rng.integers(13, size=20_000):
        a, ra, *_ = plain.step(action)
        b, rb, *_ = more.step(action)
        np.testing.assert_array_equal(a, b[:n])
        assert ra == rb
        now = int(b[plain.observation_names.index("room")])
        if now != room:  # computed here from the rooms seen, step by step
            came, room, moves = room, now, moves + 1
        assert b[n] == came
    assert moves >= 4  # the random walk went through doorways, both ways
    with pytest.raises(ConfigError, match="came_from"):
        _remembering(came_from="yes")
