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

from acquire_pymunk._argtypes import SEED, Formatter, Parser, integer, positive_number
from acquire_pymunk.errors import ConfigError, RunError
from acquire_pymunk.scenario import (
    MAX_PHASE_STEPS,
    SensorSpec,
    bundled_scenarios,
    load_scenario,
    n_room_scenario,
)

__all__ = ["build_parser", "main"]

log = logging.getLogger("acquire_pymunk")


def _cmd_scenario_list(args: argparse.Namespace) -> int:
    names = bundled_scenarios()
    width = max(map(len, names), default=0)
    for name in names:
        if args.names:
            print(name)
        else:
            s = load_scenario(name)
            doors = f"{s.n_doors} door" + ("s" if s.n_doors != 1 else "")
            blocks = f", {len(s.obstacles)} obstacles" if s.obstacles else ""
            print(f"{name:<{width}}  {s.n_rooms} rooms, {doors}{blocks}  {s.description}")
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
        name=args.name or Path(args.out).stem,
        moving_food=args.moving_food,
        sensors=SensorSpec(
            door_sides=args.door_sides, compass=args.compass, came_from=args.came_from
        ),
    )
    path = Path(args.out)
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
    out.parent.mkdir(parents=True, exist_ok=True)  # a bad place fails before the rollout
    env = ForagingEnv(args.scenario, backend=args.backend)
    traj = rollout(env, args.policy, args.steps, args.seed)
    title = f"{env.scenario.name}: {args.policy} policy, {args.backend}, {args.steps} steps"
    if out.suffix.lower() == ".png":
        save_trajectory(env, traj, out, title)
    else:
        save_animation(env, traj, out, title, max_frames=args.frames)
    print(f"{len(traj.eaten_at)} food eaten in {args.steps} steps; wrote {out}")
    return 0


def _scenario_parsers(sub, common: dict) -> None:
    sc = sub.add_parser("scenario", help="list, show and generate scenario files", **common)
    scs = sc.add_subparsers(dest="scenario_command", required=True, parser_class=Parser)
    p = scs.add_parser("list", help="the bundled scenarios", **common)
    p.add_argument("--names", action="store_true", help="print only the names")
    p.set_defaults(func=_cmd_scenario_list)
    p = scs.add_parser("show", help="validate a scenario, print a summary, draw its map", **common)
    p.add_argument("scenario", help="bundled name or path to a .toml file")
    p.add_argument("--picture", metavar="FILE.png", help="save a map of the world")
    p.set_defaults(func=_cmd_scenario_show)
    p = scs.add_parser("new", help="write an n-room scenario file", **common)
    p.add_argument("--rooms", type=integer(2, 256), required=True, help="number of rooms")
    p.add_argument("--layout", choices=["row", "grid"], default="row", help="room arrangement")
    p.add_argument("--room-size", type=positive_number, default=10.0, help="room side in feet")
    p.add_argument("--door-width", type=positive_number, default=3.0, help="door width in feet")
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
    p.add_argument(
        "--moving-food", type=integer(1, MAX_PHASE_STEPS), default=0, metavar="STEPS",
        help="the food moves: its pair of rooms changes every STEPS steps, cycling through "
        "pairs that share no room with the last where they can",
    )  # fmt: skip
    p.add_argument("-o", "--out", "--output", dest="out", required=True, metavar="FILE.toml",
                   help="file to write")  # fmt: skip
    p.set_defaults(func=_cmd_scenario_new)


def _world_parsers(sub, common: dict) -> None:
    p = sub.add_parser(
        "validate", help="check the Pymunk backend against the analytic dynamics", **common
    )
    p.add_argument("scenarios", nargs="*", metavar="SCENARIO", help="default: all bundled")
    p.add_argument("--rollouts", type=integer(1, 10_000), default=20, help="rollouts per world")
    p.add_argument("--steps", type=integer(1, 10_000_000), default=5000, help="steps per rollout")
    p.add_argument("--seed", type=SEED, default=0, help="root seed of the rollouts")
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
    p.add_argument("--steps", type=integer(1, 10_000_000), default=2000, help="steps to simulate")
    p.add_argument("--seed", type=SEED, default=0, help="seed of the policy and the world")
    p.add_argument(
        "--frames", type=integer(1, 100_000), default=300, help="most frames in an animation"
    )
    p.add_argument("-o", "--out", required=True, metavar="FILE", help=".png (path) or .gif/.mp4")
    p.set_defaults(func=_cmd_simulate)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``acquire-pymunk``."""
    from acquire_pymunk._version import package_version
    from acquire_pymunk.experiments import arguments

    # -v works before or after the subcommand; SUPPRESS keeps a subcommand from resetting it
    verbose = argparse.ArgumentParser(add_help=False)
    verbose.add_argument(
        "-v", "--verbose", action="store_true", default=argparse.SUPPRESS, help="log progress"
    )
    common = {"parents": [verbose], "formatter_class": Formatter}
    parser = Parser(
        prog="acquire-pymunk",
        description="acQuire-macros on a Pymunk-backed robot foraging world.",
        formatter_class=Formatter,
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress")
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    _scenario_parsers(sub, common)
    _world_parsers(sub, common)
    arguments.agents_parsers(sub, common)
    arguments.run_parser(sub, common)
    arguments.folder_parsers(sub, common)
    arguments.study_parsers(sub, common)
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
    except BrokenPipeError:  # the reader went away (``| head``): nothing more to say
        sys.stderr.close()
        return 141
    except OSError as err:  # a full disk, a read-only folder, a vanished file …
        where = f"{err.filename}: " if err.filename else ""
        print(f"error: {where}{err.strerror or err}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
