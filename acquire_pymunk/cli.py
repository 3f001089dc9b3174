"""The ``acquire-pymunk`` command line.

Subcommands:
    scenario list | show | new   inspect, check and generate scenario files
    validate                     compare the Pymunk backend with the analytic dynamics
    simulate                     roll out a simple policy and save a picture or animation
    agents | agents show KIND    the agent kinds; a kind's whole configuration as an agent file
    run                          run an experiment (the paper's: --preset paper) and plot it
    plot                         Figure 2 and report.md of an experiment folder
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from acquire_pymunk.errors import ConfigError, RunError
from acquire_pymunk.experiments.config import MAX_RUNS, MAX_STEPS
from acquire_pymunk.scenario import (
    SensorSpec,
    bundled_scenarios,
    load_scenario,
    n_room_scenario,
)

__all__ = ["build_parser", "main"]

log = logging.getLogger("acquire_pymunk")


def _cmd_scenario_list(args: argparse.Namespace) -> int:
    for name in bundled_scenarios():
        if args.names:
            print(name)
        else:
            s = load_scenario(name)
            blocks = f", {len(s.obstacles)} obstacles" if s.obstacles else ""
            print(f"{name:<14} {s.n_rooms} rooms, {s.n_doors} doors{blocks}  {s.description}")
    return 0


def _cmd_scenario_show(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    print(scenario.summary())
    if args.picture:
        from acquire_pymunk.render import world_figure

        path = Path(args.picture)
        path.parent.mkdir(parents=True, exist_ok=True)
        world_figure(scenario).savefig(path)
        print(f"map written to {path}")
    return 0


def _cmd_scenario_new(args: argparse.Namespace) -> int:
    scenario = n_room_scenario(
        args.rooms,
        args.layout,
        room_size=args.room_size,
        door_width=args.door_width,
        name=args.name or Path(args.output).stem,
        sensors=SensorSpec(
            door_sides=args.door_sides, compass=args.compass, came_from=args.came_from
        ),
    )
    path = Path(args.output)
    path.parent.mkdir(parents=True, exist_ok=True)
    scenario.save(path)
    load_scenario(path)  # what we write must read back
    print(f"wrote {path}: {scenario.n_rooms} rooms, {scenario.n_doors} doors ({args.layout})")
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from acquire_pymunk.validate import ValidationReport, compare_backends

    names = args.scenarios or bundled_scenarios()
    scenarios = [load_scenario(n) for n in names]  # fail on a bad file before any rollout
    print(ValidationReport.header())
    failed = 0
    for scenario in scenarios:
        report = compare_backends(
            scenario, rollouts=args.rollouts, steps=args.steps, seed=args.seed
        )
        print(report.row(), flush=True)
        failed += not report.ok
    if failed:
        print(f"{failed} scenario(s) FAILED validation", file=sys.stderr)
        return 1
    print("all scenarios: zero collision-decision mismatches, free motion exact")
    return 0


def _cmd_simulate(args: argparse.Namespace) -> int:
    from acquire_pymunk.env import ForagingEnv
    from acquire_pymunk.simulate import rollout, save_animation, save_trajectory

    out = Path(args.out)
    if out.suffix.lower() not in (".png", ".gif", ".mp4"):
        raise ConfigError("--out", str(out), "must end in .png, .gif or .mp4")
    env = ForagingEnv(args.scenario, backend=args.backend)
    traj = rollout(env, args.policy, args.steps, args.seed)
    title = f"{env.scenario.name}: {args.policy} policy, {args.backend}, {args.steps} steps"
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix.lower() == ".png":
        save_trajectory(env, traj, out, title)
    else:
        save_animation(env, traj, out, title, max_frames=args.frames)
    print(f"{len(traj.eaten_at)} food eaten in {args.steps} steps; wrote {out}")
    return 0


def _integer(lo: int, hi: int):
    """An argparse type: an integer in [lo, hi]."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"{value} is not in [{lo:,}, {hi:,}]")
        return value

    parse.__name__ = "integer"
    return parse


def _positive_number(text: str) -> float:
    """An argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"{text} is not a positive finite number")
    return value


def _probability(text: str) -> float:
    """An argparse type: a number in [0, 1]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"{text} is not in [0, 1]")
    return value


_COUNT = _integer(1, MAX_STEPS)
"""Runs, steps and curve strides: the limits of an experiment's config, said the same way."""
MAX_WATCH_STEPS = 1_000_000
"""``watch`` keeps every step's position and macro to draw them."""
_SEED = _integer(0, 2**63 - 1)
_MAX_WORKERS = 1024


class _Parser(argparse.ArgumentParser):
    """Argument errors as one line, like every other error of the command."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


class _Formatter(argparse.HelpFormatter):
    """Each flag's default once: appended where the flag has one (and its help does not name
    it already); flags whose default comes from the preset say so in their help."""

    def __init__(self, prog: str) -> None:
        super().__init__(prog, max_help_position=32)

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            default in (None, False, argparse.SUPPRESS)
            or "default" in text
            or not action.option_strings
        ):
            return text
        return f"{text} (default: %(default)s)"


def _scenario_parsers(sub, common: dict) -> None:
    sc = sub.add_parser("scenario", help="list, show and generate scenario files", **common)
    scs = sc.add_subparsers(dest="scenario_command", required=True, parser_class=_Parser)
    p = scs.add_parser("list", help="the bundled scenarios", **common)
    p.add_argument("--names", action="store_true", help="print only the names")
    p.set_defaults(func=_cmd_scenario_list)
    p = scs.add_parser("show", help="validate a scenario, print a summary, draw its map", **common)
    p.add_argument("scenario", help="bundled name or path to a .toml file")
    p.add_argument("--picture", metavar="FILE.png", help="save a map of the world")
    p.set_defaults(func=_cmd_scenario_show)
    p = scs.add_parser("new", help="write an n-room scenario file", **common)
    p.add_argument("--rooms", type=_integer(2, 256), required=True, help="number of rooms")
    p.add_argument("--layout", choices=["row", "grid"], default="row", help="room arrangement")
    p.add_argument("--room-size", type=_positive_number, default=10.0, help="room side in feet")
    p.add_argument("--door-width", type=_positive_number, default=3.0, help="door width in feet")
    p.add_argument("--name", help="scenario name (default: the file's stem)")
    p.add_argument(
        "--door-sides",
        action="store_true",
        help="the robot senses each side's doorway (tells a room's doors apart)",
    )
    p.add_argument(
        "--compass",
        action="store_true",
        help="the robot has a compass: the ranges due east, north, west, south and its heading",
    )
    p.add_argument(
        "--came-from",
        action="store_true",
        help="the robot remembers the room it was in before this one (one step of memory)",
    )
    p.add_argument("-o", "--output", required=True, metavar="FILE.toml", help="file to write")
    p.set_defaults(func=_cmd_scenario_new)


def _world_parsers(sub, common: dict) -> None:
    p = sub.add_parser(
        "validate", help="check the Pymunk backend against the analytic dynamics", **common
    )
    p.add_argument("scenarios", nargs="*", metavar="SCENARIO", help="default: all bundled")
    p.add_argument("--rollouts", type=_integer(1, 10_000), default=20, help="rollouts per world")
    p.add_argument("--steps", type=_integer(1, 10_000_000), default=5000, help="steps per rollout")
    p.add_argument("--seed", type=_SEED, default=0, help="root seed of the rollouts")
    p.set_defaults(func=_cmd_validate)
    p = sub.add_parser(
        "simulate", help="roll out a simple policy and save a picture or animation", **common
    )
    p.add_argument("scenario", help="bundled name or path to a .toml file")
    p.add_argument(
        "--backend", choices=["pymunk", "analytic"], default="pymunk", help="physics backend"
    )
    p.add_argument(
        "--policy", choices=["random", "forward"], default="forward", help="the policy to roll out"
    )
    p.add_argument("--steps", type=_integer(1, 10_000_000), default=2000, help="steps to simulate")
    p.add_argument("--seed", type=_SEED, default=0, help="seed of the policy and the world")
    p.add_argument(
        "--frames", type=_integer(1, 100_000), default=300, help="most frames in an animation"
    )
    p.add_argument("--out", required=True, metavar="FILE", help=".png (path) or .gif/.mp4")
    p.set_defaults(func=_cmd_simulate)


def _agents_parsers(sub, common: dict) -> None:
    from acquire_pymunk.experiments import commands

    ag = sub.add_parser("agents", help="the agent kinds, and a kind as an agent file", **common)
    ags = ag.add_subparsers(dest="agents_command", parser_class=_Parser)
    p = ags.add_parser("list", help="every registered kind (the default)", **common)
    p = ags.add_parser(
        "show", help="a kind's whole configuration as an agent file (--agent FILE.toml)", **common
    )
    p.add_argument("kind", help="a registered kind, or an agent file to resolve")
    p.add_argument("-o", "--output", metavar="FILE.toml", help="write it here, not to stdout")
    ag.set_defaults(func=commands.cmd_agents, agents_command="list")


def _run_parser(sub, common: dict) -> None:
    from acquire_pymunk.experiments import commands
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
    p.add_argument("--filter", help="the filter-macro of every acQuire agent (room, paper, auto)")
    p.add_argument(
        "--runs", type=_integer(1, MAX_RUNS), help="runs per agent (default: the preset's, or 30)"
    )
    p.add_argument("--steps", type=_COUNT, help="steps per run (default: the preset's, or 1M)")
    p.add_argument("--seed", type=_SEED, help="root seed; run k gets its k-th child (default: 0)")
    p.add_argument("--curve-stride", type=_COUNT, help="steps between points of the reward curve")
    p.add_argument(
        "--set", action="extend", nargs="+", metavar="KEY=VALUE",
        help="learning/discovery parameters (auto.KEY: the auto filter's); each key once",
    )  # fmt: skip
    p.add_argument(
        "--workers", type=_integer(1, _MAX_WORKERS), help="local processes (default: the CPUs)"
    )
    p.add_argument("--scheduler", help="Dask scheduler tcp://HOST:PORT ($DASK_SCHEDULER_ADDRESS)")
    p.add_argument(
        "--connect-timeout", type=_positive_number, default=10.0,
        help="seconds to wait for the Dask scheduler",
    )  # fmt: skip
    p.add_argument("--out", required=True, metavar="DIR", help="the experiment folder")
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


def _folder_parsers(sub, common: dict) -> None:
    """``plot``, ``evaluate`` and ``watch``: commands on a finished experiment folder."""
    from acquire_pymunk.experiments import commands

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
    p.add_argument("--steps", type=_COUNT, default=100_000, help="steps per agent")
    p.add_argument("--epsilon", type=_probability, default=0.0, help="exploration (0: greedy)")
    p.add_argument(
        "--learning", action="store_true", help="keep learning (what freezing an agent costs)"
    )
    p.add_argument(
        "--workers", type=_integer(1, _MAX_WORKERS), help="local processes (default: the CPUs)"
    )
    p.set_defaults(func=commands.cmd_evaluate)
    p = sub.add_parser(
        "watch", help="draw or animate a saved agent (path coloured by its running macro)",
        **common,
    )  # fmt: skip
    p.add_argument("source", metavar="DIR|FILE", help="an experiment folder, or an agent file")
    p.add_argument("--run", help="the run whose agent to watch, e.g. acquire-3 (with DIR)")
    p.add_argument("-o", "--out", default="watch.gif", help="a .gif animation or a .png still")
    p.add_argument("--steps", type=_integer(1, MAX_WATCH_STEPS), default=2_000,
                   help="steps to watch (a drawing of each: at most 1M)")  # fmt: skip
    p.add_argument("--seed", type=_SEED, default=0, help="the episode's seed")
    p.add_argument("--epsilon", type=_probability, default=0.0, help="exploration (0: greedy)")
    p.add_argument(
        "--scenario", default="two_rooms", help="the world of an agent file (a folder has its own)"
    )
    p.set_defaults(func=commands.cmd_watch)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``acquire-pymunk``."""
    from acquire_pymunk._version import package_version

    # -v works before or after the subcommand; SUPPRESS keeps a subcommand from resetting it
    verbose = argparse.ArgumentParser(add_help=False)
    verbose.add_argument(
        "-v", "--verbose", action="store_true", default=argparse.SUPPRESS, help="log progress"
    )
    common = {"parents": [verbose], "formatter_class": _Formatter}
    parser = _Parser(
        prog="acquire-pymunk",
        description="acQuire-macros on a Pymunk-backed robot foraging world.",
        formatter_class=_Formatter,
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress")
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    _scenario_parsers(sub, common)
    _world_parsers(sub, common)
    _agents_parsers(sub, common)
    _run_parser(sub, common)
    _folder_parsers(sub, common)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    for arg in argv:  # names and paths are written into files that must read back as UTF-8
        try:
            arg.encode("utf-8")
        except UnicodeEncodeError:
            shown = arg.encode("utf-8", "surrogateescape").decode("utf-8", "replace")
            print(f"error: argument {shown!r} is not UTF-8 text: names and paths must be",
                  file=sys.stderr)  # fmt: skip
            return 2
    args = parser.parse_args(argv)
    args.argv = argv
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(asctime)s %(levelname)s %(message)s",
    )
    try:
        return int(args.func(args))
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except RunError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except OSError as err:  # a full disk, a read-only folder, a vanished file …
        where = f"{err.filename}: " if err.filename else ""
        print(f"error: {where}{err.strerror or err}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
