"""The experiment subcommands' arguments: ``agents``, ``run``, ``plot``, ``evaluate``, ``watch``,
``tune`` and ``study`` (their work is ``experiments.commands``)."""

from __future__ import annotations

from acquire_pymunk._argtypes import (
    COUNT,
    MAX_WATCH_STEPS,
    MAX_WORKERS,
    RUNS,
    SEED,
    Parser,
    integer,
    positive_number,
    probability,
)
from acquire_pymunk.experiments import commands

__all__ = ["agents_parsers", "folder_parsers", "run_parser", "study_parsers"]


def agents_parsers(sub, common: dict) -> None:

    ag = sub.add_parser("agents", help="the agent kinds, and a kind as an agent file", **common)
    ags = ag.add_subparsers(dest="agents_command", parser_class=Parser)
    p = ags.add_parser("list", help="every registered kind (the default)", **common)
    p = ags.add_parser(
        "show", help="a kind's whole configuration as an agent file (--agent FILE.toml)", **common
    )
    p.add_argument("kind", help="a registered kind, or an agent file to resolve")
    p.add_argument("-o", "--out", "--output", dest="out", metavar="FILE.toml",
                   help="write it here, not to stdout")  # fmt: skip
    ag.set_defaults(func=commands.cmd_agents, agents_command="list")


def run_parser(sub, common: dict) -> None:
    from acquire_pymunk.experiments.config import PRESETS

    p = sub.add_parser(
        "run",
        help="run an experiment: runs x steps per agent, resumable; then plot it",
        description="Without --preset or --config: the default acquire and primitive agents, "
        "30 runs x 1M steps on two_rooms. Flags override the preset or config; --set changes a "
        "parameter of every agent that has it.",
        **common,
    )
    p.add_argument("--preset", choices=sorted(PRESETS), help="a named experiment")
    p.add_argument("--config", metavar="FILE", help="an experiment's config.toml to run again")
    p.add_argument("--scenario", help="bundled name or .toml path (default: two_rooms)")
    p.add_argument("--backend", choices=["pymunk", "analytic"], help="physics (default: pymunk)")
    p.add_argument(
        "--agent", nargs="+", metavar="KIND",
        help="registered kinds (acquire-pymunk agents) or agent files (.toml)",
    )  # fmt: skip
    p.add_argument(
        "--filter", help="the filter-macro of every acQuire agent (room, paper, auto, band)"
    )
    p.add_argument("--runs", type=RUNS, help="runs per agent (default: the preset's, or 30)")
    p.add_argument("--steps", type=COUNT, help="steps per run (default: the preset's, or 1M)")
    p.add_argument("--seed", type=SEED, help="root seed; run k gets its k-th child (default: 0)")
    p.add_argument("--curve-stride", type=COUNT, help="steps between points of the reward curve")
    p.add_argument(
        "--set", action="extend", nargs="+", metavar="KEY=VALUE",
        help="learning/discovery parameters; each key once",
    )  # fmt: skip
    _executor_flags(p)
    p.add_argument("-o", "--out", required=True, metavar="DIR", help="the experiment folder")
    p.add_argument("--force", action="store_true", help="discard a different experiment in DIR")
    p.add_argument(
        "--init-from", metavar="DIR|FILE",
        help="carry the macros of trained agents into every run (a folder run with "
        "--save-agents: run k of agent A takes A-k's; or one agent file)",
    )  # fmt: skip
    p.add_argument(
        "--init-agent", metavar="AGENT", help="with --init-from DIR: take every run's from AGENT"
    )
    p.add_argument(
        "--save-agents", action="store_true",
        help="keep every run's trained agent in DIR/agents/ (for evaluate, watch, --init-from)",
    )  # fmt: skip
    p.add_argument("--no-plot", action="store_true", help="skip the figures and report")
    p.add_argument("--log", action="store_true", help="cumulative reward on a log axis")
    p.set_defaults(func=commands.cmd_run)


def folder_parsers(sub, common: dict) -> None:
    """``plot``, ``evaluate`` and ``watch``: commands on a finished experiment folder."""

    p = sub.add_parser(
        "plot", help="Figure 2, report.md and the CSV tables of an experiment folder", **common
    )
    p.add_argument("dir", metavar="DIR", help="the experiment folder")
    p.add_argument("--log", action="store_true", help="cumulative reward on a log axis")
    p.set_defaults(func=commands.cmd_plot)
    p = sub.add_parser(
        "evaluate", help="run an experiment's saved agents with learning off", **common
    )
    p.add_argument("dir", metavar="DIR", help="an experiment folder run with --save-agents")
    p.add_argument("--steps", type=COUNT, default=100_000, help="steps per agent")
    p.add_argument("--epsilon", type=probability, default=0.01,
                   help="exploration (0: greedy, whose loops nothing breaks)")  # fmt: skip
    p.add_argument(
        "--learning", action="store_true", help="keep learning (what freezing an agent costs)"
    )
    p.add_argument(
        "--workers", type=integer(1, MAX_WORKERS), help="local processes (default: the CPUs)"
    )
    p.set_defaults(func=commands.cmd_evaluate)
    p = sub.add_parser(
        "watch", help="draw or animate a saved agent (path coloured by its running macro)",
        **common,
    )  # fmt: skip
    p.add_argument("source", metavar="DIR|FILE", help="an experiment folder, or an agent file")
    p.add_argument("--run", help="the run whose agent to watch, e.g. acquire-3 (with DIR)")
    p.add_argument("-o", "--out", default="watch.gif", help="a .gif animation or a .png still")
    p.add_argument("--steps", type=integer(1, MAX_WATCH_STEPS), default=2_000,
                   help="steps to watch (a drawing of each: at most 1M)")  # fmt: skip
    p.add_argument("--seed", type=SEED, default=0, help="the episode's seed")
    p.add_argument("--epsilon", type=probability, default=0.01,
                   help="exploration (0: greedy, whose loops nothing breaks)")  # fmt: skip
    p.add_argument(
        "--scenario", default="two_rooms", help="the world of an agent file (a folder has its own)"
    )
    p.set_defaults(func=commands.cmd_watch)


def _executor_flags(p) -> None:
    p.add_argument(
        "--workers", type=integer(1, MAX_WORKERS), help="local processes (default: the CPUs)"
    )
    p.add_argument("--scheduler", help="Dask scheduler tcp://HOST:PORT ($DASK_SCHEDULER_ADDRESS)")
    p.add_argument(
        "--connect-timeout", type=positive_number, default=10.0,
        help="seconds to wait for the Dask scheduler",
    )  # fmt: skip


def study_parsers(sub, common: dict) -> None:
    """``tune`` and ``study``: the fair protocol's commands."""
    p = sub.add_parser(
        "tune", help="tune an agent on pilot seeds: every point of a declared space, scored",
        description="Every point of --space is a trial of --runs runs x --steps steps on the "
        "pilot root seed --seed, scored by the mean food at --score; DIR/trials.csv has every "
        "trial, DIR/tuned.toml the best as a complete agent file. Resumable.",
        **common,
    )  # fmt: skip
    p.add_argument("agent", metavar="AGENT", help="a registered kind or an agent file (.toml)")
    p.add_argument("--scenario", default="two_rooms", help="bundled name or .toml path")
    p.add_argument(
        "--space", action="extend", nargs="+", required=True, metavar="KEY=V1,V2",
        help="a key --set accepts and its values; the grid is the product of every key's",
    )  # fmt: skip
    p.add_argument("--runs", type=RUNS, default=5, help="pilot runs per trial")
    p.add_argument("--steps", type=COUNT, default=300_000, help="steps per pilot run")
    p.add_argument("--seed", type=SEED, default=1, help="the pilot root seed")
    p.add_argument("--at", type=COUNT, nargs="+", default=[], help="checkpoints reported")
    p.add_argument("--score", type=COUNT, help="the checkpoint scored (default: --steps)")
    p.add_argument("--sampler", choices=["grid", "tpe"], default="grid", help="the points tried")
    p.add_argument("--trials", type=integer(1, 10_000), help="with tpe: how many trials")
    p.add_argument("--backend", choices=["pymunk", "analytic"], default="pymunk", help="physics")
    p.add_argument("--init-from", metavar="DIR|FILE", help="carried macros, as run --init-from")
    _executor_flags(p)
    p.add_argument("-o", "--out", required=True, metavar="DIR", help="the tuning's folder")
    p.set_defaults(func=commands.cmd_tune)
    p = sub.add_parser(
        "study", help="run a study file's tunings and folders, and write its tables", **common
    )
    p.add_argument("file", metavar="FILE.toml", help="the study file")
    p.add_argument("-o", "--out", metavar="DIR", help="where its tunings and folders live")
    p.add_argument("--dry-run", action="store_true", help="check the file, list what it runs")
    p.add_argument("--update", metavar="PAGE.md", help="rewrite the page's tables from DIR")
    p.add_argument(
        "--only", nargs="+", metavar="TABLE",
        help="only these tables, and the tunings and folders they need (run, listed, rewritten)",
    )  # fmt: skip
    _executor_flags(p)
    p.set_defaults(func=commands.cmd_study)
