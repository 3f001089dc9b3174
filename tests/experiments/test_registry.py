"""The agent registry: one place names, builds and describes every agent kind."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from acquire_pymunk import ConfigError
from acquire_pymunk.cli import build_parser, main
from acquire_pymunk.discovery import DiscoveryConfig
from acquire_pymunk.discovery.filters import FILTERS, MacroFilter, register_filter
from acquire_pymunk.experiments import AGENT_KINDS, AgentSpec, ExperimentConfig, register_agent
from acquire_pymunk.experiments.runner import make_agent
from acquire_pymunk.learning.agents import PrimitiveQAgent


@pytest.fixture
def eager():
    """A new kind, registered in one call (and removed afterwards)."""

    def build(env, config):
        learning = replace(config.learning, epsilon=0.3)
        return PrimitiveQAgent(
            env.scenario, env.observation_names, int(env.action_space.n), learning
        )

    spec = register_agent(AgentSpec("eager", "primitive Q-learning, ε = 0.3", build))
    yield spec
    del AGENT_KINDS["eager"]


def test_a_registered_kind_runs_from_the_command_line(eager, tmp_path):
    out = tmp_path / "x"
    argv = ["run", "--agent", "eager", "primitive", "--runs", "1", "--steps", "3000",
            "--curve-stride", "500", "--workers", "1", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    runs = {r["agent"] for r in json.loads((out / "summary.json").read_text())["runs"]}
    assert runs == {"eager", "primitive"}
    assert "| eager | 1 |" in (out / "report.md").read_text()


def test_cli_choices_come_from_the_registry(eager):
    choices = next(
        a for a in build_parser()._subparsers._group_actions[0].choices["run"]._actions
        if a.dest == "agent"
    ).choices  # fmt: skip
    assert list(choices) == list(AGENT_KINDS) and "eager" in choices


def test_unknown_kinds_are_errors_everywhere():
    with pytest.raises(ConfigError, match="unknown agent"):
        ExperimentConfig(agents=("wizard",))
    with pytest.raises(ConfigError, match="unknown agent"):
        make_agent("wizard", None, ExperimentConfig())
    with pytest.raises(ConfigError, match="registered already"):
        register_agent(AGENT_KINDS["primitive"])


class _Nothing(MacroFilter):
    """A third filter: accept no proposal (a control whose runs never grow a macro)."""

    name = "nothing"
    description = "accepts no macro"

    def accept(self, agent, proposal) -> bool:
        self.seen += 1
        return False

    seen = 0


def test_a_registered_filter_runs_from_the_command_line(tmp_path):
    f = register_filter(_Nothing())
    try:
        out = tmp_path / "x"
        argv = ["run", "--agent", "acquire", "--filter", "nothing", "--runs", "1", "--steps",
                "60000", "--curve-stride", "1000", "--workers", "1", "--out", str(out)]  # fmt: skip
        assert main(argv) == 0
        run = json.loads((out / "summary.json").read_text())["runs"][0]
        assert run["macros"] == [] and f.seen > 0  # it was asked, and it said no
        with pytest.raises(ConfigError, match="must be one of 'paper', 'auto', 'room', 'nothing'"):
            ExperimentConfig(discovery=DiscoveryConfig(filter="nope"))
    finally:
        del FILTERS["nothing"]


def _patient(env, config):
    """A module-level builder: picklable, so its kind can travel to any worker."""
    return PrimitiveQAgent(env.scenario, env.observation_names, int(env.action_space.n))


def test_a_run_carries_its_kind_so_workers_need_no_registry(tmp_path):
    from acquire_pymunk import load_scenario
    from acquire_pymunk.experiments import LocalExecutor
    from acquire_pymunk.experiments.runner import Task, execute_run

    spec = register_agent(AgentSpec("patient", "primitive Q-learning", _patient))
    config = ExperimentConfig(agents=("patient",), runs=2, steps=2000, curve_stride=500)
    tasks = [Task(config, load_scenario("two_rooms"), "patient", k, spec) for k in range(2)]
    del AGENT_KINDS["patient"]  # the workers, forked from here on, do not know the name
    results = list(LocalExecutor(2).map_unordered(execute_run, tasks))
    assert sorted(r.name for r in results) == ["patient-0", "patient-1"]


def test_a_variant_is_a_picklable_builder_with_replaced_parameters():
    import pickle

    from acquire_pymunk.env import ForagingEnv
    from acquire_pymunk.experiments.registry import Variant

    variant = pickle.loads(pickle.dumps(Variant("acquire", {"epsilon": 0.2}, {"k": 7})))
    agent = variant(ForagingEnv("two_rooms", backend="analytic"), ExperimentConfig())
    assert agent.config.epsilon == 0.2 and agent.discovery.k == 7
    with pytest.raises(ConfigError, match="variant"):
        Variant("primitive", {"epsilonn": 0.2})(ForagingEnv("two_rooms"), ExperimentConfig())


def test_the_paper_kinds_and_preset_hold_the_papers_configuration():
    from acquire_pymunk.env import ForagingEnv
    from acquire_pymunk.experiments.config import preset
    from acquire_pymunk.experiments.registry import PAPER_DISCOVERY, PAPER_LEARNING

    paper = preset("paper")
    for key, value in PAPER_LEARNING.items():
        assert getattr(paper.learning, key) == value, key
    assert paper.discovery.subgoal == PAPER_DISCOVERY["subgoal"]
    env = ForagingEnv("two_rooms", backend="analytic")
    improved = preset("improved")
    built = make_agent("acquire-paper", env, improved)
    assert built.config == replace(improved.learning, **PAPER_LEARNING)
    assert built.discovery == replace(improved.discovery, **PAPER_DISCOVERY)
    door = make_agent("doorway-paper", env, improved)
    assert door.config == replace(improved.learning, **PAPER_LEARNING)


def test_the_defaults_are_round_9s_kinds_and_the_old_defaults_keep_a_name():
    """Round 10: ``acquire`` and ``doorway`` build what ``acquire-early-near`` and
    ``doorway-joint-replay`` build; ``acquire-interrupt`` and ``doorway-interrupt`` build the
    defaults of rounds 6-9, whatever the config's defaults are now."""
    from acquire_pymunk.env import ForagingEnv
    from acquire_pymunk.experiments.registry import INTERRUPT_DISCOVERY, INTERRUPT_LEARNING
    from acquire_pymunk.learning import LearningConfig

    env, config = ForagingEnv("two_rooms", backend="analytic"), ExperimentConfig()
    for default, kind in (("acquire", "acquire-early-near"), ("doorway", "doorway-joint-replay")):
        a, b = make_agent(default, env, config), make_agent(kind, env, config)
        assert a.config == b.config and getattr(a, "discovery", None) == getattr(
            b, "discovery", None
        )
    old = make_agent("acquire-interrupt", env, config)
    assert old.config == LearningConfig(**INTERRUPT_LEARNING)
    assert old.discovery == DiscoveryConfig(**INTERRUPT_DISCOVERY)
    assert (old.config.interruption, old.config.macro_features, old.config.macro_replay) == (
        True, "split", 0,
    )  # fmt: skip
    assert (old.discovery.k, old.discovery.candidate_order) == (10, "support")
    assert make_agent("doorway-interrupt", env, config).config == old.config
    control = make_agent("acquire-interrupt-unreachable", env, config)
    assert control.config == old.config
    assert control.discovery == replace(old.discovery, subgoal="unreachable")
