"""Agents and the run loop: the shared interface, records, determinism, and evidence of learning."""

from __future__ import annotations

import math

import numpy as np
import pytest

import acquire_pymunk as ap
from acquire_pymunk import ConfigError, ForagingEnv, LearningConfig, run_agent
from acquire_pymunk.learning import Agent, DoorwaySubgoal, doorway_subgoals
from acquire_pymunk.learning.kernels import records as R


class RandomAgent:
    """Uniform random primitives (the yardstick)."""

    macros: list = []  # noqa: RUF012
    running_macro = -1

    def seed(self, seed):
        self._rng = np.random.default_rng(seed)

    def start(self, obs):
        return int(self._rng.integers(13))

    def step(self, reward, obs):
        return int(self._rng.integers(13))


def agents_for(env):
    s, names = env.scenario, env.observation_names
    return {
        "primitive": ap.PrimitiveQAgent(s, names, 13),
        "doorway": ap.DoorwayMacroAgent(s, names, 13),
        "scripted": ap.ScriptedForager(names),
    }


def test_every_agent_has_the_interface():
    env = ForagingEnv()
    for agent in agents_for(env).values():
        assert isinstance(agent, Agent)


def test_doorway_agent_has_one_macro_per_room():
    env = ForagingEnv("four_rooms")
    agent = ap.DoorwayMacroAgent(env.scenario, env.observation_names, 13)
    assert [m.name for m in agent.macros] == ["doorway-A", "doorway-B", "doorway-C", "doorway-D"]
    assert agent.q.n_actions == 13 + 4


def test_doorway_subgoal_holds_at_the_door_of_its_room():
    env = ForagingEnv()
    g = doorway_subgoals(env.scenario, env.observation_names, 1.0)[0]
    assert isinstance(g, DoorwaySubgoal)
    at_door, _ = env.reset(options={"state": {"x": 9.5, "y": 5.0}})
    far, _ = env.reset(options={"state": {"x": 3.0, "y": 5.0}})
    other_room, _ = env.reset(options={"state": {"x": 10.5, "y": 5.0, "theta": 0.0}})
    assert g.reached(at_door) and not g.available(at_door)
    assert not g.reached(far) and g.available(far)
    assert not g.reached(other_room) and not g.available(other_room)


def test_an_enter_the_room_doorway_macro_starts_only_in_the_other_rooms():
    env = ForagingEnv()
    g = doorway_subgoals(env.scenario, env.observation_names, 1.0, "outside")[0]
    at_door, _ = env.reset(options={"state": {"x": 9.5, "y": 5.0}})
    far, _ = env.reset(options={"state": {"x": 3.0, "y": 5.0}})
    other_room, _ = env.reset(options={"state": {"x": 15.0, "y": 5.0, "theta": 0.0}})
    assert g.reached(at_door) and not g.available(at_door)
    assert not g.reached(far) and not g.available(far)  # its own room: not started there
    assert not g.reached(other_room) and g.available(other_room)
    with pytest.raises(TypeError, match="doorway_initiation"):  # measured no gain: it left
        LearningConfig(doorway_initiation="outside")


def test_shared_side_macros_reach_that_sides_doorway_of_any_room_and_start_where_it_has_one():
    from acquire_pymunk.learning.subgoals import BandSubgoal
    from acquire_pymunk.scenario import SensorSpec, n_room_scenario

    s = n_room_scenario(9, layout="grid").replace(sensors=SensorSpec(door_sides=True))
    env = ForagingEnv(s, backend="analytic")
    goals = doorway_subgoals(s, env.observation_names, 1.5, macros="sides_shared")
    assert [g.name for g in goals] == [f"doorway-{k}" for k in ("east", "north", "west", "south")]
    east = goals[0]
    assert isinstance(east, BandSubgoal) and east.initiation == "sensed" and east.room_index < 0
    corner, _ = env.reset(options={"state": {"x": 5.0, "y": 5.0}})  # room A: east and north
    a_east, _ = env.reset(options={"state": {"x": 9.0, "y": 5.0}})
    e_east, _ = env.reset(options={"state": {"x": 19.0, "y": 15.0}})  # the middle room's
    c_room, _ = env.reset(options={"state": {"x": 25.0, "y": 5.0}})  # room C: no east doorway
    assert east.available(corner) and not east.reached(corner)
    assert east.reached(a_east) and east.reached(e_east) and not east.available(a_east)
    assert not east.available(c_room) and not east.reached(c_room)
    west = goals[2]
    assert not west.available(corner) and west.available(c_room)
    with pytest.raises(ConfigError, match="door_sides"):
        doorway_subgoals(n_room_scenario(9, layout="grid"),
                         ForagingEnv(n_room_scenario(9, layout="grid")).observation_names, 1.5,
                         macros="sides_shared")  # fmt: skip
    agent = ap.DoorwayMacroAgent(
        s, env.observation_names, 13,
        LearningConfig(doorway_macros="sides_shared", macro_features="sides_shared"),
    )  # fmt: skip
    assert agent.n_macros == 4
    # each reads its side's tiling only (1 of 5), which has no room: one policy for every room
    first, last = agent.bank.subgoal_codes[0][[R.SG_TILE_FIRST, R.SG_TILE_LAST], 0]
    assert (first, last) == (1, 2)
    assert "room" not in agent.macro_coder.spec.tilings[1].variables


def test_a_sensed_band_starts_only_below_its_sensors_nothing_there_reading():
    from acquire_pymunk.learning.subgoals import BandSubgoal

    g = BandSubgoal("b", 0, -math.inf, 1.0, initiation="sensed", sensed=10.0)
    assert g.available(np.array([5.0])) and not g.reached(np.array([5.0]))
    assert not g.available(np.array([10.0])) and not g.available(np.array([0.5]))
    assert g.reached(np.array([0.5]))
    with pytest.raises(ConfigError, match="initiation"):
        BandSubgoal("b", 0, -math.inf, 1.0, initiation="room")  # a room initiation needs a room


def test_a_band_with_start_rooms_starts_only_in_them():
    from acquire_pymunk.learning.subgoals import BandSubgoal

    # entry 0 is the room: the whole of room 2, to start from rooms 1 and 3 only
    g = BandSubgoal("into-2", 0, -math.inf, math.inf, room_index=0, room=2, initiation="rooms",
                    start_rooms=(1, 3))  # fmt: skip
    assert [g.available(np.array([float(r)])) for r in range(5)] == [
        False, True, False, True, False
    ]  # fmt: skip
    assert g.reached(np.array([2.0])) and not g.reached(np.array([1.0]))
    assert g.code().rooms == 0b1010
    top = BandSubgoal("b", 0, -math.inf, math.inf, room_index=0, room=0, initiation="rooms",
                      start_rooms=(62,))  # fmt: skip
    assert top.available(np.array([62.0])) and not top.available(np.array([63.0]))
    for bad in [dict(start_rooms=()), dict(start_rooms=(1, 63)), dict(start_rooms=(-1,))]:
        with pytest.raises(ConfigError, match="start_rooms"):
            BandSubgoal("b", 0, 0.0, 1.0, room_index=0, room=2, initiation="rooms", **bad)
    with pytest.raises(ConfigError, match="start_rooms"):  # a set of rooms only with 'rooms'
        BandSubgoal("b", 0, 0.0, 1.0, room_index=0, room=2, initiation="outside", start_rooms=(1,))
    with pytest.raises(ConfigError, match="initiation"):
        BandSubgoal("b", 0, 0.0, 1.0, initiation="rooms", start_rooms=(1,))  # needs a room


def test_run_records_rewards_and_macros(backend):
    env = ForagingEnv(backend=backend)
    agent = ap.DoorwayMacroAgent(env.scenario, env.observation_names, 13)
    rec = run_agent(env, agent, 3000, seed=1)
    assert rec.rewards.shape == (3000,) and rec.rewards.dtype == np.float64
    assert rec.running_macro.shape == (3000,)
    assert set(np.unique(rec.running_macro)) <= {-1, 0, 1}
    ran = rec.running_macro >= 0
    assert ran.any()  # ε-greedy with ties picks macros too
    assert sum(m.executions for m in rec.macros) >= 1
    assert rec.reward_per(1000).shape == (3,)


def test_same_seed_same_run_and_other_seeds_differ():
    def run(seed):
        env = ForagingEnv(backend="analytic")
        agent = ap.PrimitiveQAgent(
            env.scenario, env.observation_names, 13, LearningConfig(initial_value=1.0)
        )
        return run_agent(env, agent, 4000, seed=seed, record_positions=True)

    a, b, c = run(7), run(7), run(8)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.rewards, b.rewards)
    assert not np.array_equal(a.positions, c.positions)


def test_scripted_forager_eats_often():
    env = ForagingEnv(backend="analytic")
    rec = run_agent(env, ap.ScriptedForager(env.observation_names), 10_000, seed=0)
    assert rec.total_reward > 200  # ~2,750 per 100k steps on two_rooms


def test_run_agent_rejects_bad_step_counts():
    env = ForagingEnv()
    with pytest.raises(ConfigError, match="steps"):
        run_agent(env, ap.ScriptedForager(env.observation_names), 0)


@pytest.mark.parametrize(
    "kwargs,field",
    [
        ({"alpha": 0.0}, "alpha"),
        ({"gamma": 1.5}, "gamma"),
        ({"epsilon": -0.1}, "epsilon"),
        ({"macro_timeout": 0}, "macro_timeout"),
        ({"initial_value": float("nan")}, "initial_value"),
        ({"interruption": "yes"}, "interruption"),
        ({"main_features": "no_door"}, "main_features"),
    ],
)
def test_bad_learning_config_names_the_field(kwargs, field):
    with pytest.raises(ConfigError) as err:
        LearningConfig(**kwargs)
    assert err.value.field == field


def test_a_primitive_learner_beats_a_random_policy():
    """Evidence of learning in seconds: 30k steps on two_rooms with a larger step size.

    Measured with these seeds: the learner eats 37 and 50, the random policy 6 and 8.
    """
    learned = random = 0.0
    for seed in (0, 1):
        env = ForagingEnv("two_rooms", backend="analytic")
        config = LearningConfig(alpha=0.2, initial_value=1.0)
        agent = ap.PrimitiveQAgent(env.scenario, env.observation_names, 13, config)
        learned += run_agent(env, agent, 30_000, seed=seed).total_reward
        random += run_agent(env, RandomAgent(), 30_000, seed=seed).total_reward
    assert learned >= 3 * random
    assert learned >= 60


def test_a_wrapped_env_gives_the_same_run_as_the_fast_path():
    """run_agent's no-copy path (a ForagingEnv) and its generic path (gym.make) agree."""
    import gymnasium as gym

    from acquire_pymunk.discovery import SubgoalMap

    def run(env):
        agent = ap.DoorwayMacroAgent(env.unwrapped.scenario, env.unwrapped.observation_names, 13)
        smap = SubgoalMap(env.unwrapped.scenario)
        rec = run_agent(env, agent, 3000, seed=2, record_positions=True, observers=[smap])
        return rec, smap

    (a, ma), (b, mb) = run(ForagingEnv()), run(gym.make(ap.ENV_ID))
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.rewards, b.rewards)
    np.testing.assert_array_equal(a.running_macro, b.running_macro)
    np.testing.assert_array_equal(ma.macro_counts, mb.macro_counts)


def test_progress_is_reported_every_so_many_steps():
    env = ForagingEnv(backend="analytic")
    seen: list[int] = []
    run_agent(env, ap.ScriptedForager(env.observation_names), 2500, progress=seen.append,
              progress_every=1000)  # fmt: skip
    assert seen == [1000, 2000, 2500]
    with pytest.raises(ConfigError, match="progress_every"):
        run_agent(env, ap.ScriptedForager(env.observation_names), 10, progress_every=0)


def test_the_subgoal_kind_runs_on_the_default_path():
    """A macro's status is its subgoal's code, tested in the compiled step: a macro whose band
    lies in a room that does not exist is never available and never starts; a subgoal with only
    Python methods is refused (it would be silently ignored)."""
    env = ForagingEnv("two_rooms")
    names = env.observation_names
    nowhere = ap.BandSubgoal("nowhere", names.index("door_distance"), 0.0, 1.0,
                             room_index=names.index("room"), room=99, initiation="room")  # fmt: skip
    agent = ap.MacroQAgent(env.scenario, names, 13, ap.LearningConfig(epsilon=1.0), [nowhere])
    run_agent(env, agent, 3000, seed=0)
    assert [m.executions for m in agent.macros] == [0]
    usual = ap.DoorwayMacroAgent(env.scenario, names, 13, ap.LearningConfig(epsilon=1.0))
    run_agent(env, usual, 3000, seed=0)
    assert sum(m.executions for m in usual.macros) > 0

    class PythonOnly:
        name = "python"

        def reached(self, obs):
            return False

        def available(self, obs):
            return True

    with pytest.raises(ConfigError, match=r"subgoal.*code"):
        ap.MacroQAgent(env.scenario, names, 13, None, [PythonOnly()])


def test_doorless_main_features_reach_the_agents_main_values_only():
    env = ForagingEnv("two_rooms", backend="analytic")
    names, scenario = env.observation_names, env.scenario
    paper = ap.PrimitiveQAgent(scenario, names, 13, LearningConfig())
    blind = ap.DoorwayMacroAgent(scenario, names, 13, LearningConfig(main_features="doorless"))
    assert "door_distance" in paper.coder.spec.tilings[0].variables
    assert not {"door_distance", "door_bearing"} & {
        v for t in blind.coder.spec.tilings for v in t.variables
    }
    assert blind.coder.n_active == paper.coder.n_active == 10
    assert "door_distance" in blind.macro_coder.spec.tilings[0].variables  # the macros still see it
    rec = run_agent(env, blind, 3000, seed=1)  # and the compiled step runs on the smaller tiling
    assert len(rec.rewards) == 3000
