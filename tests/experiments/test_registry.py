"""Agent classes, kinds and agent files: one place names, configures and builds every agent."""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
import textwrap
from dataclasses import replace
from pathlib import Path

import pytest

from acquire_pymunk import ConfigError, LearningConfig
from acquire_pymunk.cli import main
from acquire_pymunk.discovery import PAPER_DISCOVERY, DiscoveryConfig
from acquire_pymunk.discovery.filters import FILTERS, MacroFilter, register_filter
from acquire_pymunk.env import ForagingEnv
from acquire_pymunk.experiments import (
    AGENT_CLASSES,
    AGENT_KINDS,
    PRESETS,
    AgentClass,
    AgentKind,
    ExperimentConfig,
    agent_file_text,
    agent_kind,
    preset,
    read_agent_file,
    register_agent,
    register_agent_class,
)
from acquire_pymunk.experiments.runner import make_agent
from acquire_pymunk.learning import PAPER_LEARNING
from acquire_pymunk.learning.baselines import PrimitiveQAgent

ROOT = Path(__file__).resolve().parents[2]


def build_eager(env, kind):
    """A module-level builder: picklable, so its class can travel to any worker."""
    return PrimitiveQAgent(env.scenario, env.observation_names, int(env.action_space.n),
                           kind.learning)  # fmt: skip


@pytest.fixture
def eager():
    """A new class and a kind of it, registered in one call each (and removed afterwards)."""
    register_agent_class(AgentClass("eager-class", build_eager))
    kind = register_agent(AgentKind("eager", "eager-class", "primitive Q-learning, ε = 0.3",
                                    LearningConfig(epsilon=0.3)))  # fmt: skip
    yield kind
    del AGENT_KINDS["eager"], AGENT_CLASSES["eager-class"]


def test_a_registered_kind_runs_from_the_command_line(eager, tmp_path):
    out = tmp_path / "x"
    argv = ["run", "--agent", "eager", "primitive", "--runs", "1", "--steps", "3000",
            "--curve-stride", "500", "--workers", "1", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    runs = {r["agent"] for r in json.loads((out / "summary.json").read_text())["runs"]}
    assert runs == {"eager", "primitive"}
    assert "| eager | 1 |" in (out / "report.md").read_text()
    assert 'agent = "eager-class"' in (out / "config.toml").read_text()


def test_unknown_names_are_errors_everywhere():
    with pytest.raises(ConfigError, match="unknown"):
        ExperimentConfig(agents=("wizard",))
    with pytest.raises(ConfigError, match="unknown"):
        make_agent("wizard", ForagingEnv())
    with pytest.raises(ConfigError, match="unknown"):
        AgentKind("x", "wizard-class")
    with pytest.raises(ConfigError, match="registered already"):
        register_agent(AGENT_KINDS["primitive"])
    with pytest.raises(ConfigError, match="discovery"):
        AgentKind("x", "primitive", discovery=DiscoveryConfig())
    with pytest.raises(ConfigError, match="learning"):
        AgentKind("x", "scripted", learning=LearningConfig())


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
        with pytest.raises(ConfigError, match=r"must be one of 'paper', 'auto', .*'nothing'"):
            DiscoveryConfig(filter="nope")
    finally:
        del FILTERS["nothing"]


def test_a_run_carries_its_class_so_workers_need_no_registry(eager):
    from acquire_pymunk import load_scenario
    from acquire_pymunk.experiments import LocalExecutor
    from acquire_pymunk.experiments.runner import Task, execute_run

    config = ExperimentConfig(agents=(eager,), runs=2, steps=2000, curve_stride=500)
    cls = AGENT_CLASSES["eager-class"]
    tasks = [Task(config, load_scenario("two_rooms"), eager, k, cls) for k in range(2)]
    del AGENT_CLASSES["eager-class"]  # the workers, forked from here on, do not know the name
    try:
        results = list(LocalExecutor(2).map_unordered(execute_run, tasks))
    finally:
        AGENT_CLASSES["eager-class"] = cls
    assert sorted(r.name for r in results) == ["eager-0", "eager-1"]


def test_every_kind_means_the_same_under_every_preset():
    for name, fields in PRESETS.items():
        config = preset(name)
        for kind in config.agents:
            assert kind == agent_kind(kind.name), (name, kind.name)
            assert pickle.loads(pickle.dumps(kind)) == kind
        assert config.names == tuple(fields["agents"])


def test_the_paper_kinds_hold_the_papers_configuration():
    env = ForagingEnv("two_rooms", backend="analytic")
    acq, door = make_agent("acquire-paper", env), make_agent("doorway-paper", env)
    assert acq.config == door.config == LearningConfig(**PAPER_LEARNING)
    assert acq.discovery == DiscoveryConfig(**PAPER_DISCOVERY)
    assert make_agent("acquire", env).config == LearningConfig()
    control = agent_kind("acquire-unreachable")
    assert control.discovery == replace(DiscoveryConfig(), subgoal="unreachable")
    assert control.learning == LearningConfig()


def test_an_agent_file_round_trips_a_kind_and_a_variant_is_a_file(tmp_path):
    for kind in AGENT_KINDS.values():
        path = tmp_path / f"{kind.name}.toml"
        path.write_text(agent_file_text(kind))
        assert read_agent_file(path) == kind
    short = tmp_path / "acquire-slow.toml"  # extends a kind: its values fill the rest
    text = "[learning]\nalpha = 0.02\n[discovery]\nk = 9\n"
    short.write_text('extends = "acquire"\n' + text)
    kind = read_agent_file(short)
    assert kind.name == "acquire-slow" and kind.learning == LearningConfig(alpha=0.02)
    assert kind.discovery.k == 9 and kind.agent == "acquire"
    assert kind.description == AGENT_KINDS["acquire"].description
    assert ExperimentConfig(agents=(str(short), "primitive")).names == ("acquire-slow", "primitive")
    short.write_text('agent = "acquire"\n' + text)  # without it, a file holds every key
    with pytest.raises(ConfigError, match=r"lacks description, role, colour, learning\.gamma"):
        read_agent_file(short)
    shown = tmp_path / "acquire-k10.toml"  # agents show: a variant, named by its file's stem
    shown.write_text(agent_file_text(AGENT_KINDS["acquire"], variant=True).replace(
        "k = 5", "k = 10"))  # fmt: skip
    kind = read_agent_file(shown)
    assert kind.name == "acquire-k10" and kind.discovery.k == 10
    assert kind.description.startswith("a variant of acquire")
    assert ExperimentConfig(agents=(str(shown), "acquire", "primitive")).names == (
        "acquire-k10", "acquire", "primitive")  # fmt: skip


@pytest.mark.parametrize(
    "path", sorted((ROOT / "docs" / "results" / "agents").glob("*.toml")), ids=lambda p: p.stem
)
def test_every_agent_file_a_results_page_runs_reads_under_its_own_name(path):
    """The results pages' commands run these files: each must still read, as the kind its file
    is named after (a renamed or retired option would break a published command)."""
    kind = read_agent_file(path)  # complete: it holds every key (or it would be refused)
    assert kind.name == path.stem
    assert path.read_text().startswith(f"# acquire-pymunk agent kind '{path.stem}'")


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ('agent = "acquire"\n[learning]\nalhpa = 0.1\n', "learning.alhpa"),
        ('agent = "acquire"\n[learning]\nalpha = 2.0\n', "learning.alpha = 2.0"),
        ('agent = "acquire"\n[discovery.auto]\nprune_age = 0\n', "discovery.auto"),
        ('agent = "primitive"\n[discovery]\nk = 3\n', "discovery"),
        ('agent = "acquire"\nrole = "boss"\n', "role"),
        ('agent = "acquire"\nflavour = 1\n', "flavour"),
        ("[learning]\nalpha = 0.1\n", "agent"),
        ('agent = "acquire"\n[learning\n', "not a readable agent file"),
    ],
    ids=["key", "value", "auto", "part", "role", "top", "class", "toml"],
)
def test_a_bad_agent_file_names_the_file_the_key_and_the_value(tmp_path, text, needle):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        read_agent_file(path)
    assert str(path) in str(err.value) and needle in str(err.value)


def test_agents_show_prints_a_file_that_run_accepts(tmp_path, capsys):
    assert main(["agents"]) == 0
    listing = capsys.readouterr().out
    assert all(name in listing for name in AGENT_KINDS)
    path = tmp_path / "mine.toml"
    assert main(["agents", "show", "doorway", "-o", str(path)]) == 0
    mine = read_agent_file(path)  # the kind's every value, under its file's name
    assert mine.name == "mine" and mine.description.startswith("a variant of doorway")
    assert replace(mine, name="doorway", description=agent_kind("doorway").description) == (
        agent_kind("doorway"))  # fmt: skip
    out = tmp_path / "x"
    assert main(["run", "--agent", str(path), "doorway", "--runs", "1", "--steps", "2000",
                 "--curve-stride", "500", "--workers", "1", "--no-plot", "--out",
                 str(out)]) == 0  # fmt: skip
    assert (out / "runs" / "mine-0.npz").is_file() and (out / "runs" / "doorway-0.npz").is_file()


def test_plugins_from_an_installed_package_reach_the_cli_and_a_resumed_folder(tmp_path):
    """An entry point in acquire_pymunk.plugins registers a class, a kind and a filter; the
    command line runs them, and a later process (plot, resume) finds them again."""
    site = tmp_path / "site"
    (site / "plugpkg").mkdir(parents=True)
    (site / "plugpkg" / "__init__.py").write_text(
        textwrap.dedent("""
        from acquire_pymunk.discovery.filters import MacroFilter, register_filter
        from acquire_pymunk.experiments import AgentClass, AgentKind, register_agent, register_agent_class
        from acquire_pymunk.experiments.registry import build_primitive

        class Never(MacroFilter):
            name = "never"
            def accept(self, agent, proposal):
                return False

        def register():
            register_agent_class(AgentClass("plug-primitive", build_primitive))
            register_agent(AgentKind("plugged", "plug-primitive", "a plugin's kind"))
            register_filter(Never())
    """)
    )
    dist = site / "plugpkg-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: plugpkg\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[acquire_pymunk.plugins]\nplug = plugpkg:register\n")
    env = {**os.environ, "PYTHONPATH": f"{site}{os.pathsep}{ROOT}"}
    out = tmp_path / "x"
    cli = [sys.executable, "-m", "acquire_pymunk.cli"]
    run = [*cli, "run", "--agent", "plugged", "acquire", "--filter", "never", "--runs", "1",
           "--steps", "2000", "--curve-stride", "500", "--workers", "1", "--out", str(out)]  # fmt: skip
    for argv in (run, run, [*cli, "plot", str(out)]):  # a run, its resume, a plot
        done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr[-2000:]
    assert 'agent = "plug-primitive"' in (out / "config.toml").read_text()
    assert "| plugged | 1 |" in (out / "report.md").read_text()


def test_every_published_agent_file_runs_as_its_digest_says():
    """Every agent file under docs/results is complete, and a short run of it (and its whole
    configuration) is what its digest pins (``agent_file_digests``)."""
    import json

    from tests.experiments import agent_file_digests as D

    expected = json.loads(D.DIGESTS.read_text())
    assert sorted(expected) == sorted(str(p.relative_to(D.ROOT)) for p in D.agent_files())
    assert D.all_digests() == expected


@pytest.mark.parametrize(
    ("part", "key", "only", "other"),
    [("learning", "macro_off_policy", "true", "false"),
     ("discovery", "progress_entries", '"heading_free"', '"any"')],
)  # fmt: skip
def test_a_retired_key_reads_at_its_only_value_and_is_refused_at_another(part, key, only, other,
                                                                        tmp_path):  # fmt: skip
    """A folder or file written before a switch left still reads where it held the value that
    is now the only behaviour."""
    base = agent_file_text(AGENT_KINDS["acquire"], variant=True)
    path = tmp_path / "old.toml"
    path.write_text(base.replace(f"[{part}]\n", f"[{part}]\n{key} = {only}\n", 1))
    kind = read_agent_file(path)
    assert replace(kind, name="acquire", description=AGENT_KINDS["acquire"].description) == (
        AGENT_KINDS["acquire"])  # fmt: skip
    path.write_text(base.replace(f"[{part}]\n", f"[{part}]\n{key} = {other}\n", 1))
    with pytest.raises(ConfigError, match=rf"{part}\.{key} = .*left the package"):
        read_agent_file(path)


def test_a_file_written_before_a_key_came_reads_at_the_value_from_before_it(tmp_path):
    """A complete file lacking an added key (``agent_file.ADDED``) is still complete: the key
    reads as the behaviour from before it, never as a later default."""
    from acquire_pymunk.experiments.agent_file import ADDED

    base = agent_file_text(AGENT_KINDS["primitive-lambda"], variant=True)
    path = tmp_path / "old.toml"
    for (part, key), before in ADDED.items():
        assert f"\n{key} = " in base
        path.write_text("\n".join(x for x in base.split("\n") if not x.startswith(f"{key} = ")))
        assert getattr(getattr(read_agent_file(path), part), key) == before


def test_a_retired_table_reads_where_every_value_it_holds_is_its_only_one(tmp_path):
    """The ``auto`` filter's thresholds left the configuration (they are the filter's own): a
    file holding them at their values reads as before, one holding another is refused."""
    base = agent_file_text(AGENT_KINDS["acquire"], variant=True)
    path = tmp_path / "old.toml"
    for table in ("prune_age = 50000\nprune_every = 1000\n", "prune_min_greedy = 0.002\n"):
        path.write_text(base + "\n[discovery.auto]\n" + table)
        assert read_agent_file(path).discovery == AGENT_KINDS["acquire"].discovery
    for table in ("prune_age = 9\n", "prune_age = 50000\nsomething = 1\n"):
        path.write_text(base + "\n[discovery.auto]\n" + table)
        with pytest.raises(ConfigError, match=r"discovery\.auto = .*left the package"):
            read_agent_file(path)
    path.write_text(base.replace("[learning]\n", "[learning]\nmacro_initial_value = 0.5\n", 1))
    with pytest.raises(
        ConfigError, match=r"learning\.macro_initial_value = 0\.5.*left the package"
    ):
        read_agent_file(path)
