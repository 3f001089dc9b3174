"""A run's compiled loop (``kernels.loop``) is the Python loop, step for step, on every backend and
agent kind, and it is used only where it is the agent's own step."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import acquire_pymunk as ap
from acquire_pymunk.discovery import AcquireMacrosAgent, SubgoalMap
from acquire_pymunk.experiments.registry import AGENT_KINDS
from acquire_pymunk.learning import run as run_module

KINDS = ["primitive", "doorway", "acquire", "acquire-paper", "scripted"]


def _run(kind, backend, steps, compiled, monkeypatch, seed=7):
    env = ap.ForagingEnv("two_rooms", backend=backend)
    agent = AGENT_KINDS[kind].build(env)
    smap = SubgoalMap(env.scenario)
    with monkeypatch.context() as m:
        if not compiled:
            m.setattr(run_module._Run, "compiled_loop", lambda self: None)
        else:
            m.setattr(run_module, "CHUNK", 5_000)  # many re-entries
        rec = ap.run_agent(env, agent, steps, seed, observers=[smap], record_positions=True)
    return rec, smap, agent


@pytest.mark.parametrize("kind", KINDS)
def test_the_compiled_loop_is_the_python_loop(kind, backend, monkeypatch):
    steps = 60_000 if kind.startswith("acquire") else 20_000
    (a, ma, ga), (b, mb, gb) = (
        _run(kind, backend, steps, compiled, monkeypatch) for compiled in (False, True)
    )
    np.testing.assert_array_equal(a.rewards, b.rewards)
    np.testing.assert_array_equal(a.running_macro, b.running_macro)
    np.testing.assert_array_equal(a.positions, b.positions)
    n = min(len(ma.counts), len(mb.counts))
    np.testing.assert_array_equal(ma.counts[:n], mb.counts[:n])
    assert not ma.counts[n:].any() and not mb.counts[n:].any()
    if ma.macro_counts is not None or mb.macro_counts is not None:
        np.testing.assert_array_equal(ma.macro_counts, mb.macro_counts)
    assert [(m.name, m.executions, m.successes) for m in a.macros] == [
        (m.name, m.executions, m.successes) for m in b.macros
    ]
    if isinstance(ga, AcquireMacrosAgent):
        assert ga.kmeans.n == gb.kmeans.n and ga.current_cluster == gb.current_cluster
        np.testing.assert_array_equal(ga.kmeans.centres, gb.kmeans.centres)
        assert len(ga.trajectories.finished) == len(gb.trajectories.finished)
    if kind == "acquire":
        assert a.macros  # discovery ran in Python between compiled chunks
    if kind == "doorway":
        assert ma.macro_counts.any()


@pytest.mark.parametrize("kind", ["primitive", "scripted"])
def test_refills_of_both_streams_change_nothing(kind, monkeypatch):
    """The loop stops when a random stream runs low and Python refills it: with small blocks it
    stops every few draws, of the agent's stream and of the food's (random respawn points
    draw), and the run is the Python loop's."""
    import dataclasses

    from acquire_pymunk.learning import rng
    from acquire_pymunk.scenario import RespawnRule

    monkeypatch.setattr(rng, "BLOCK", 260)
    s = ap.load_scenario("two_rooms")
    s = s.replace(food=dataclasses.replace(s.food, respawn=RespawnRule.RANDOM_POINT))
    out = []
    for compiled in (False, True):
        env = ap.ForagingEnv(s)
        agent = AGENT_KINDS[kind].build(env)
        with monkeypatch.context() as m:
            if not compiled:
                m.setattr(run_module._Run, "compiled_loop", lambda self: None)
            out.append(ap.run_agent(env, agent, 30_000, 2, record_positions=True))
        assert env.task.draws and len(env.task.stream.raw) == 260 + rng.MARGIN
    if kind == "scripted":
        assert out[0].total_reward >= 5  # the food's stream was drawn from, and refilled
    np.testing.assert_array_equal(out[0].rewards, out[1].rewards)
    np.testing.assert_array_equal(out[0].positions, out[1].positions)


def test_the_loop_is_used_only_where_it_is_the_agents_step():
    env = ap.ForagingEnv("two_rooms")
    agents = {k: AGENT_KINDS[k].build(env) for k in KINDS}
    for agent in agents.values():
        assert run_module._Run(env, agent, None, None, None, []).compiled_loop() is not None

    class Tweaked(ap.PrimitiveQAgent):
        def step(self, reward, obs):
            return super().step(reward, obs)

    tweaked = Tweaked(env.scenario, env.observation_names, 13)

    class Counter:
        def observe(self, obs, x, y, agent):
            pass

    prim = agents["primitive"]
    assert run_module._Run(env, tweaked, None, None, None, []).compiled_loop() is None
    assert run_module._Run(env, prim, None, None, None, [Counter()]).compiled_loop() is None
    wrapped = gym.make(ap.ENV_ID)
    assert run_module._Run(wrapped, prim, None, None, None, []).compiled_loop() is None
    python_world = ap.ForagingEnv("two_rooms", backend="analytic")
    python_world.task.world.ints[0] = 2  # BACKEND_PYTHON: the simulator steps in Python
    assert run_module._Run(python_world, prim, None, None, None, []).compiled_loop() is None
    prim.force_choices([3])
    assert run_module._Run(env, prim, None, None, None, []).compiled_loop() is None


def test_an_observer_still_sees_every_step_on_the_python_loop():
    seen = []

    class Counter:
        def observe(self, obs, x, y, agent):
            seen.append((x, y))

    env = ap.ForagingEnv("two_rooms")
    rec = ap.run_agent(env, AGENT_KINDS["primitive"].build(env), 3_000, 0, observers=[Counter()],
                       record_positions=True)  # fmt: skip
    assert len(seen) == 3_000
    np.testing.assert_array_equal(np.array(seen), rec.positions)
