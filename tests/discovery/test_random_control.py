"""The random-subgoal control (``DiscoveryConfig.subgoal_source = "random"``, ``acquire-random``)."""

import numpy as np
import pytest

from acquire_pymunk.discovery.config import DiscoveryConfig
from acquire_pymunk.env import ForagingEnv
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments.registry import agent_kind
from acquire_pymunk.learning.run import run_agent

STEPS = 40_000


def _run(kind: str, seed: int = 5):
    env = ForagingEnv("two_rooms", backend="analytic")
    agent = agent_kind(kind).build(env)
    return agent, run_agent(env, agent, STEPS, seed=seed)


def test_random_subgoals_come_as_discovered_ones_do_but_from_other_visited_clusters():
    found, found_rec = _run("acquire")
    rand, rand_rec = _run("acquire-random")
    first = found.macros[0].created_at
    assert first == rand.macros[0].created_at  # the same first peak: the same run until then
    assert np.array_equal(found_rec.rewards[:first], rand_rec.rewards[:first])
    clusters = rand.subgoal_clusters
    assert len(clusters) >= 1 and np.all((clusters >= 0) & (clusters < rand.kmeans.n))
    assert set(clusters.tolist()) != set(found.subgoal_clusters.tolist())


def test_the_random_control_is_seeded():
    a, ra = _run("acquire-random")
    b, rb = _run("acquire-random")
    assert np.array_equal(ra.rewards, rb.rewards)
    assert [m.name for m in a.macros] == [m.name for m in b.macros]


def test_an_unknown_subgoal_source_is_refused():
    with pytest.raises(ConfigError, match="subgoal_source"):
        DiscoveryConfig(subgoal_source="oracle")


def test_the_control_stream_follows_the_constructor_seed():
    env = ForagingEnv("two_rooms", backend="analytic")

    def draw(seed):
        kind = agent_kind("acquire-random")
        agent = type(kind.build(env))(
            env.scenario, env.observation_names, 13, discovery=kind.discovery, seed=seed
        )
        return int(agent._control.integers(2**62))

    assert draw(1) == draw(1) != draw(2)
