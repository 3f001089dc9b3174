"""The experiment commands of ``acquire-pymunk``: ``run``, ``plot`` and ``agents``.

Each takes the parsed arguments (``cli.build_parser``) and returns the exit status; every check
happens before anything runs or is written.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import signal
import sys
from collections.abc import Iterator
from pathlib import Path

from acquire_pymunk.errors import ConfigError

__all__ = ["cmd_agents", "cmd_plot", "cmd_run", "cmd_study", "cmd_tune", "experiment_config"]

log = logging.getLogger("acquire_pymunk")


def experiment_config(args: argparse.Namespace):
    from dataclasses import replace

    from acquire_pymunk.experiments.config import (
        ExperimentConfig,
        config_from_toml,
        parse_overrides,
        preset,
        with_overrides,
    )

    sets = parse_overrides(args.set or [])
    if args.filter and "filter" in sets and sets["filter"] != args.filter:
        raise ConfigError(
            "--set filter",
            sets["filter"],
            f"contradicts --filter {args.filter}; give the filter once",
        )
    if args.config and args.preset:
        raise ConfigError("--config", args.config, "give --config or --preset, not both")
    if args.config:
        config = config_from_toml(args.config)
    else:
        config = preset(args.preset) if args.preset else ExperimentConfig()
    changes = {
        key: value
        for key, value in (
            ("scenario", args.scenario),
            ("backend", args.backend),
            ("agents", tuple(args.agent) if args.agent else None),
            ("runs", args.runs),
            ("steps", args.steps),
            ("seed", args.seed),
            ("curve_stride", args.curve_stride),
            ("init_from", getattr(args, "init_from", None)),
            ("init_agent", getattr(args, "init_agent", None)),
        )
        if value is not None
    }
    if changes:
        config = replace(config, **changes)
    items = list(args.set or [])
    if args.filter and "filter" not in sets:
        items.append(f"filter={args.filter}")
    return with_overrides(config, items)


def cmd_agents(args: argparse.Namespace) -> int:
    from acquire_pymunk.experiments.agent_file import agent_file_text, resolve_agent
    from acquire_pymunk.experiments.registry import AGENT_KINDS
    from acquire_pymunk.plugins import load_plugins

    if args.agents_command == "show":
        text = agent_file_text(resolve_agent(args.kind), variant=True)
        if args.out:
            path = Path(args.out)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path}")
        else:
            print(text, end="")
        return 0
    load_plugins()
    for name, kind in AGENT_KINDS.items():
        print(f"{name:<22} {kind.agent:<10} {kind.description}")
    return 0


@contextlib.contextmanager
def _stopped_by(*signums: int) -> Iterator[None]:
    """Within the block, these signals stop a run as Ctrl-C does (its workers with it, the
    finished runs kept), instead of ending the process with its workers left behind."""

    def stop(signum: int, frame: object) -> None:
        raise KeyboardInterrupt(f" by {signal.Signals(signum).name}", signum)

    saved = {s: signal.signal(s, stop) for s in signums if hasattr(signal, s.name)}
    try:
        yield
    finally:
        for s, handler in saved.items():
            signal.signal(s, handler)


def cmd_run(args: argparse.Namespace) -> int:
    from acquire_pymunk.experiments.folder import check_out_dir
    from acquire_pymunk.experiments.report import write_report
    from acquire_pymunk.experiments.runner import run_experiment

    config = experiment_config(args)  # every check happens before anything runs
    out = check_out_dir(args.out)
    executor = _executor(args)
    log.info(
        "experiment: %s runs x %s steps of %s on %s (%s) -> %s",
        config.runs, config.steps, list(config.names), config.scenario,
        config.backend.value, out,
    )  # fmt: skip
    try:
        with _stopped_by(signal.SIGTERM, signal.SIGHUP):
            results = run_experiment(
                config, out, executor, force=args.force,
                command_line=["acquire-pymunk", *args.argv], save_agents=args.save_agents,
            )  # fmt: skip
    except KeyboardInterrupt as stop:
        kept = len(list((out / "runs").glob("*.npz"))) if (out / "runs").is_dir() else 0
        print(
            f"interrupted{stop.args[0] if stop.args else ''}: {kept} finished run(s) kept in "
            f"{out / 'runs'}; run the same command again to resume",
            file=sys.stderr,
        )
        return 128 + (stop.args[1] if len(stop.args) > 1 else signal.SIGINT)
    finally:
        executor.close()
    if not _finished_now(out):
        print(f"nothing to run: all {len(results)} runs in {out}/runs were finished already")
    print(f"{len(results)} runs in {out}/runs; summary in {out}/summary.json")
    if not args.no_plot:
        report = write_report(out, log_scale=args.log)
        print(f"figures, tables and {report} written")
    return 0


def _finished_now(out: Path) -> list[str]:
    """The runs this invocation finished (the newest provenance record's)."""
    from acquire_pymunk.experiments.folder import PROVENANCE_FILE
    from acquire_pymunk.experiments.provenance import read_provenance

    return list((read_provenance(out / PROVENANCE_FILE) or {}).get("runs_finished", []))


def cmd_plot(args: argparse.Namespace) -> int:
    from acquire_pymunk.experiments.folder import writer_of
    from acquire_pymunk.experiments.report import write_report

    writer = writer_of(args.dir)
    if writer is not None:
        print(f"note: {args.dir} is being written by another run (pid {writer}); the report "
              "shows the runs finished so far", file=sys.stderr)  # fmt: skip
    print(f"wrote {write_report(Path(args.dir), log_scale=args.log)}")
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from acquire_pymunk.experiments.evaluate import EVALUATION_FILE, evaluate_folder
    from acquire_pymunk.experiments.executors import LocalExecutor
    from acquire_pymunk.experiments.report import write_report

    executor = LocalExecutor(args.workers)
    try:
        rows = evaluate_folder(args.dir, args.steps, args.epsilon, executor, args.learning)
    finally:
        executor.close()
    report = write_report(args.dir)
    print(f"{len(rows)} evaluations in {Path(args.dir) / EVALUATION_FILE}; table in {report}")
    return 0


def cmd_watch(args: argparse.Namespace) -> int:
    from acquire_pymunk.experiments.folder import AGENTS_DIR, agent_path, open_folder
    from acquire_pymunk.saving import load_agent
    from acquire_pymunk.scenario import load_scenario
    from acquire_pymunk.watch import save_watch, watch

    source = Path(args.source)
    backend = "pymunk"
    if source.is_dir():
        folder = open_folder(source)
        saved = sorted(p.stem for p in (folder.path / AGENTS_DIR).glob("*.npz"))
        if args.run not in saved:
            raise ConfigError("--run", args.run, f"must be one of the saved agents {saved}")
        path, scenario = agent_path(source, args.run), folder.scenario
        backend = folder.config.backend.value
    else:
        path, scenario = source, load_scenario(args.scenario)
    agent = load_agent(path)
    w = watch(agent, scenario, args.steps, args.seed, args.epsilon, backend)
    out = save_watch(scenario, w, args.out, args.run or path.stem)
    print(f"{out} written: {args.steps} steps, ate {int(w.reward.sum())}")
    return 0


def _executor(args: argparse.Namespace):
    from acquire_pymunk.experiments.executors import DaskExecutor, LocalExecutor

    scheduler = args.scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS")
    if scheduler:
        return DaskExecutor(scheduler, timeout=args.connect_timeout)
    return LocalExecutor(args.workers)


def cmd_tune(args: argparse.Namespace) -> int:
    from acquire_pymunk.experiments.folder import check_out_dir
    from acquire_pymunk.experiments.tune import TUNED_FILE, TuneSpec, best, parse_space, tune

    if args.trials and args.sampler != "tpe":
        raise ConfigError("--trials", args.trials, "is for --sampler tpe (a grid runs every point)")
    spec = TuneSpec(
        args.agent, parse_space(args.space), args.scenario, args.runs, args.steps, args.seed,
        tuple(args.at), args.score or 0, args.sampler, args.trials or 0, args.backend,
        args.init_from or "",
    )  # fmt: skip
    out = check_out_dir(args.out)
    executor = _executor(args)
    try:
        with _stopped_by(signal.SIGTERM, signal.SIGHUP):
            trials = tune(spec, out, executor, progress=print)
    finally:
        executor.close()
    top = best(trials)
    print(f"best of {len(trials)} trials: p{top.point:03d} {top.score:,.1f} food at "
          f"{spec.score_at:,}; {out / TUNED_FILE} written")  # fmt: skip
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    from acquire_pymunk.experiments.study import (
        count_of,
        needed_by,
        plan,
        read_study,
        run_study,
        study_tables,
        update_page,
    )

    study = read_study(args.file)
    part = needed_by(study, args.only) if args.only else study
    if args.dry_run:
        print("\n".join(plan(part)))
        return 0
    if not args.out:
        raise ConfigError("--out", None, "name the folder the study's tunings and folders live in")
    if args.update:
        tables = study_tables(part, args.out, args.only)
        names = update_page(args.update, tables)
        print(f"{args.update}: {count_of(names, 'table')} rewritten ({', '.join(names)})")
        return 0
    executor = _executor(args)
    try:
        with _stopped_by(signal.SIGTERM, signal.SIGHUP):
            tables = run_study(study, args.out, executor, args.only)
    finally:
        executor.close()
    where = Path(args.out) / ("tables" if args.only else "tables.md")
    print(f"{count_of(tables, 'table')} in {where}")
    return 0
