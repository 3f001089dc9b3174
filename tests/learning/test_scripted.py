"""The scripted forager's tour of the rooms: a closed walk through every room, followed by the
side sensors, compiled and in Python alike."""

from __future__ import annotations

import numpy as np
import pytest

import acquire_pymunk as ap
from acquire_pymunk.experiments.registry import AGENT_KINDS
from acquire_pymunk.learning import run as run_module
from acquire_pymunk.learning.scripted import room_tour
from acquire_pymunk.scenario import DOOR_SIDES, SensorSpec, n_room_scenario


def _sides(scenario):
    return scenario.replace(sensors=SensorSpec(door_sides=True))


@pytest.mark.parametrize(
    "scenario",
    [ap.load_scenario("two_rooms"), ap.load_scenario("three_rooms"),
     ap.load_scenario("four_rooms"), n_room_scenario(9, layout="grid"),
     n_room_scenario(7, layout="grid")],
    ids=["two_rooms", "three_rooms", "four_rooms", "grid9", "grid7"],
)  # fmt: skip
def test_the_tour_walks_through_every_room_and_leaves_each_by_the_right_side(scenario):
    rooms, sides = room_tour(scenario)
    assert set(rooms.tolist()) == set(range(scenario.n_rooms))
    assert rooms[0] == scenario.room_at(*scenario.robot.start)
    for here, there, side in zip(rooms, np.roll(rooms, -1), sides, strict=True):
        door = scenario.room_doors[here][scenario.room_door_sides[here].index(side)]
        assert set(scenario.door_openings[door].rooms) == {here, there}
        box = scenario.room_boxes[here]
        cx, cy = scenario.door_openings[door].center
        expected = {"east": cx == box[2], "west": cx == box[0], "north": cy == box[3],
                    "south": cy == box[1]}  # fmt: skip
        assert expected[DOOR_SIDES[side]]


def test_the_grid_tour_is_short():
    rooms, _ = room_tour(n_room_scenario(9, layout="grid"))
    assert len(rooms) == 12  # the shortest closed walk through the 3 x 3 grid has 10


@pytest.mark.parametrize("world", ["three_rooms", "four_rooms"])
def test_touring_eats_where_the_nearest_doorway_leads_back(world):
    """In a room of two doorways the nearest is often the one the robot came in by: steered to
    it, the forager shuttles between two rooms; on its tour it reaches every room."""
    food = {}
    for sides in (False, True):
        s = ap.load_scenario(world)
        env = ap.ForagingEnv(_sides(s) if sides else s, backend="analytic")
        food[sides] = ap.run_agent(env, AGENT_KINDS["scripted"].build(env), 20_000, 0).total_reward
    assert food[False] < 50 and food[True] > 200


def test_without_side_sensors_the_forager_is_unchanged():
    env = ap.ForagingEnv("two_rooms", backend="analytic")
    agent = AGENT_KINDS["scripted"].build(env)
    assert agent.tour.shape == (2, 0)
    assert ap.run_agent(env, agent, 10_000, 0).total_reward > 200


def test_the_tour_runs_the_same_compiled_and_in_python(backend, monkeypatch):
    s = _sides(n_room_scenario(9, layout="grid"))
    out = []
    for use_loop in (False, True):
        env = ap.ForagingEnv(s, backend=backend)
        agent = AGENT_KINDS["scripted"].build(env)
        with monkeypatch.context() as m:
            if not use_loop:
                m.setattr(run_module._Run, "compiled_loop", lambda self: None)
            out.append((ap.run_agent(env, agent, 8_000, 5, record_positions=True), agent))
    (a, ga), (b, gb) = out
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.rewards, b.rewards)
    np.testing.assert_array_equal(ga.memory, gb.memory)
    assert a.total_reward > 20  # it went round: the grid's food is in one of eight other rooms


def test_a_touring_forager_at_rest_a_little_off_its_target_drives_instead_of_waiting():
    """At rest with the target 0.045 rad off, no angular acceleration brings θ̇ within 0.02 of
    the 0.0225 wanted, and the best is none: the published controller waits (and would for
    ever); the tour's drives toward the target."""
    from acquire_pymunk.learning.kernels.steer import steer

    assert steer(0.045, 0.0, 0.0, 10.0, 0.5, 0.45, False) == 0
    assert steer(0.045, 0.0, 0.0, 10.0, 0.5, 0.45, True) in (4, 5, 6)
    assert steer(0.3, 0.0, 0.0, 10.0, 0.5, 0.45, True) == steer(0.3, 0.0, 0.0, 10.0, 0.5, 0.45,
                                                                False)  # fmt: skip


def test_a_new_run_forgets_the_last_ones_tour_and_runs_the_same():
    s = _sides(n_room_scenario(4, layout="grid"))
    env = ap.ForagingEnv(s, backend="analytic")
    agent = AGENT_KINDS["scripted"].build(env)
    a = ap.run_agent(env, agent, 3_000, 4, record_positions=True)
    assert agent.memory.any()  # somewhere on its tour
    b = ap.run_agent(env, agent, 3_000, 4, record_positions=True)
    np.testing.assert_array_equal(a.positions, b.positions)
