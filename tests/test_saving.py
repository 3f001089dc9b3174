"""Saved agents and envs continue exactly; a file that is not one of this version is one line."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

import acquire_pymunk as ap
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments.registry import AGENT_KINDS

KINDS = ["primitive", "primitive-lambda", "doorway", "acquire", "acquire-paper", "scripted"]


@pytest.mark.parametrize("kind", KINDS)
def test_a_saved_run_continues_as_if_it_never_stopped(kind, backend, tmp_path):
    """2N steps, and N steps saved, loaded and resumed for N: the same rewards, macros and
    weights."""
    n = 30_000 if kind.startswith("acquire") else 10_000
    env = ap.ForagingEnv("two_rooms", backend=backend)
    agent = AGENT_KINDS[kind].build(env)
    whole = ap.run_agent(env, agent, 2 * n, 5)
    env2 = ap.ForagingEnv("two_rooms", backend=backend)
    agent2 = AGENT_KINDS[kind].build(env2)
    first = ap.run_agent(env2, agent2, n, 5)
    ap.save_agent(agent2, tmp_path / "agent.npz")
    ap.save_env(env2, tmp_path / "env.npz")
    agent3, env3 = ap.load_agent(tmp_path / "agent.npz"), ap.load_env(tmp_path / "env.npz")
    assert type(agent3) is type(agent2) and agent3 is not agent2
    second = ap.run_agent(env3, agent3, n, resume=True)
    np.testing.assert_array_equal(whole.rewards, np.concatenate([first.rewards, second.rewards]))
    assert [(m.name, m.executions, m.successes) for m in whole.macros] == [
        (m.name, m.executions, m.successes) for m in second.macros
    ]
    if hasattr(agent, "q"):
        np.testing.assert_array_equal(agent.q._w, agent3.q._w)
        np.testing.assert_array_equal(agent.bank._w, agent3.bank._w)
    if kind == "acquire":
        np.testing.assert_array_equal(agent.kmeans.centres, agent3.kmeans.centres)
    assert env.sim.state == env3.sim.state


def test_a_file_that_is_not_an_agent_of_this_version_is_refused_in_one_line(tmp_path):
    env = ap.ForagingEnv("two_rooms", backend="analytic")
    agent = AGENT_KINDS["primitive"].build(env)
    ap.run_agent(env, agent, 200, 0)
    good = ap.save_agent(agent, tmp_path / "agent.npz")
    data = good.read_bytes()
    cases = {
        "missing.npz": None,
        "truncated.npz": data[: len(data) // 2],
        "text.npz": b"not a zip at all",
        "other.npz": None,  # an npz without a header
    }
    np.savez(tmp_path / "other.npz", x=np.arange(3))
    for name, content in cases.items():
        if content is not None:
            (tmp_path / name).write_bytes(content)
        with pytest.raises(ConfigError) as err:
            ap.load_agent(tmp_path / name)
        assert name in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(ConfigError, match="env file"):
        ap.load_env(good)  # an agent is not an env
    # a file written by another version
    with zipfile.ZipFile(good) as z:
        header = json.loads(np.load(z.open("__header__.npy")).tobytes())
    header["package"], header["format"] = "0.1.0", "acquire_pymunk agent 0"
    arrays = dict(np.load(good))
    arrays["__header__"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    np.savez(tmp_path / "old.npz", **arrays)
    with pytest.raises(ConfigError, match=r"written by acquire_pymunk 0\.1\.0"):
        ap.load_agent(tmp_path / "old.npz")


def test_only_this_packages_objects_are_saved(tmp_path):
    env = ap.ForagingEnv("two_rooms", backend="analytic")
    agent = AGENT_KINDS["primitive"].build(env)

    class Foreign:
        pass

    agent.note = Foreign()
    with pytest.raises(ConfigError, match=r"agent\.note"):
        ap.save_agent(agent, tmp_path / "agent.npz")
    assert not (tmp_path / "agent.npz").exists()


def test_a_header_naming_another_class_is_refused(tmp_path):
    env = ap.ForagingEnv("two_rooms", backend="analytic")
    agent = AGENT_KINDS["scripted"].build(env)
    good = ap.save_agent(agent, tmp_path / "agent.npz")
    arrays = dict(np.load(good))
    header = json.loads(arrays["__header__"].tobytes())
    header["root"]["cls"] = "os:system"
    arrays["__header__"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    np.savez(tmp_path / "evil.npz", **arrays)
    with pytest.raises(ConfigError, match="damaged"):
        ap.load_agent(tmp_path / "evil.npz")


def test_the_value_table_keeps_only_the_rows_in_use(tmp_path):
    env = ap.ForagingEnv("two_rooms", backend="analytic")
    agent = AGENT_KINDS["acquire"].build(env)
    ap.run_agent(env, agent, 5_000, 0)
    path = ap.save_agent(agent, tmp_path / "agent.npz")
    assert path.stat().st_size < agent.q._w.nbytes / 20
