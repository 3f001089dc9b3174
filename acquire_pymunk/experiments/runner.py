"""Running experiments: runs are pure tasks ``(config, agent, k) -> RunResult`` on an executor.

Executors: :class:`LocalExecutor` (a process pool; in this process for one worker) and
:class:`DaskExecutor` (a Dask distributed cluster), behind one ``map_unordered`` interface.
:func:`run_experiment` skips runs already on disk, writes each finished run atomically, and refuses
an output folder that holds a different experiment.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from acquire_pymunk.discovery.inverse import SubgoalMap
from acquire_pymunk.env import ForagingEnv
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments.agent_file import resolve_agent
from acquire_pymunk.experiments.config import ExperimentConfig
from acquire_pymunk.experiments.executors import (
    DASK_PROTOCOLS,
    DaskExecutor,
    Executor,
    LocalExecutor,
    check_scheduler_address,
)
from acquire_pymunk.experiments.folder import (
    agent_path,
    open_folder,
    prepare_folder,
    read_runs,
    record_finished,
    set_aside_damaged,
    set_aside_damaged_agents,
    writer_lock,
)
from acquire_pymunk.experiments.progress import (
    EVERY,
    PROGRESS_DIR,
    Progress,
    step_reporter,
    warm_up,
)
from acquire_pymunk.experiments.registry import AgentClass, AgentKind, agent_class
from acquire_pymunk.experiments.results import RunResult, run_name, write_bytes_atomic, write_tables
from acquire_pymunk.experiments.runfile import save_run
from acquire_pymunk.learning.run import run_agent
from acquire_pymunk.scenario import Scenario

__all__ = [
    "DASK_PROTOCOLS",
    "DaskExecutor",
    "Executor",
    "LocalExecutor",
    "Task",
    "check_scheduler_address",
    "execute_run",
    "load_results",
    "make_agent",
    "run_experiment",
    "run_seed",
]

log = logging.getLogger("acquire_pymunk")


class Task(NamedTuple):
    """One run: the experiment, its resolved world, the agent and the run index."""

    config: ExperimentConfig
    scenario: Scenario
    agent: AgentKind
    run: int
    agent_class: AgentClass | None = None
    """The agent's class itself, so that a worker needs no registry (a class registered in the
    caller's script is unknown to a Dask worker); default: looked up by name."""
    save_agent: bool = False
    """Return the trained agent too (``RunResult.agent_file``)."""
    progress: str = ""
    """Where the run reports its steps (``progress.step_reporter``; empty: it does not)."""


def run_seed(root: int, k: int) -> int:
    """The seed of run ``k``: the k-th child of ``SeedSequence(root)``, as an integer."""
    child = np.random.SeedSequence(root).spawn(k + 1)[k]
    return int(child.generate_state(1)[0])


def make_agent(kind: str | AgentKind, env: ForagingEnv) -> Any:
    """A fresh agent of ``kind`` (a kind, a registered name or an agent file) for ``env``.

    Raises:
        ConfigError: for a name no kind is registered under, or a bad agent file.
    """
    return resolve_agent(kind).build(env)


def execute_run(task: Task) -> RunResult:
    """Run one task from scratch; a pure function of its arguments."""
    try:
        return _execute(task)
    except ConfigError as err:
        raise err.at(f"run {run_name(task.agent.name, task.run)}") from None


def _execute(task: Task) -> RunResult:
    config, scenario, kind, k, cls, keep, progress = task
    cls = cls or agent_class(kind.agent)
    seed = run_seed(config.seed, k)
    env = ForagingEnv(scenario, backend=config.backend)
    agent = cls.build(env, kind)
    if config.init_from:  # the folder's copy of the agent this run starts from
        from acquire_pymunk.saving import load_agent
        from acquire_pymunk.transfer import carry_macros

        carry_macros(load_agent(Path(config.init_from) / f"{run_name(kind.name, k)}.npz"), agent)
    smap = SubgoalMap(env.scenario)
    observers = [smap] if cls.records_subgoals else []
    report = step_reporter(progress, run_name(kind.name, k)) if progress else None
    t0 = time.perf_counter()
    rec = run_agent(env, agent, config.steps, seed, observers=observers, progress=report,
                    progress_every=EVERY)  # fmt: skip
    seconds = time.perf_counter() - t0
    stride = config.curve_stride
    curve = np.cumsum(rec.rewards, dtype=np.int64)[stride - 1 :: stride]
    macros = [(m, False) for m in rec.macros] + [(m, True) for m in rec.dropped]
    summaries = []
    for i, (m, _) in enumerate(macros):
        if "cluster" in m.extra:
            summaries.append(smap.summary(m.extra["cluster"]))
        else:
            summaries.append(smap.macro_summary(i))
    n = len(macros)
    hist_shape = (smap.ny, smap.nx)
    agent_file = None
    if keep:
        from acquire_pymunk.saving import agent_bytes

        meta = {"run": run_name(kind.name, k), "seed": seed, "steps": config.steps}
        agent_file = agent_bytes(agent, meta)
    return RunResult(
        agent=kind.name,
        run=k,
        seed=seed,
        steps=config.steps,
        curve_stride=stride,
        curve=curve,
        total_reward=rec.total_reward,
        seconds=seconds,
        macro_names=[m.name for m, _ in macros],
        macro_created_at=np.array([m.created_at for m, _ in macros], dtype=np.int64),
        macro_executions=np.array([m.executions for m, _ in macros], dtype=np.int64),
        macro_successes=np.array([m.successes for m, _ in macros], dtype=np.int64),
        macro_subgoal_xy=np.array([(s.x, s.y) for s in summaries], dtype=np.float64).reshape(n, 2),
        macro_dropped=np.array([d for _, d in macros], dtype=bool),
        macro_histograms=np.array([s.histogram for s in summaries], dtype=np.int32).reshape(
            n, *hist_shape
        ),
        agent_file=agent_file,
    )


def load_results(out_dir: str | Path) -> list[RunResult]:
    """Every finished run of the experiment in ``out_dir``, sorted by name.

    Damaged run files are skipped with a warning.

    Raises:
        ConfigError: if ``out_dir`` is no experiment folder or holds a run of another experiment.
    """
    runs = read_runs(open_folder(out_dir))
    return sorted(runs, key=lambda r: r.name)


def run_experiment(
    config: ExperimentConfig,
    out_dir: str | Path,
    executor: Executor | None = None,
    *,
    force: bool = False,
    command_line: Sequence[str] | None = None,
    save_agents: bool = False,
) -> list[RunResult]:
    """Run every ``(agent, k)`` of ``config`` not yet in ``out_dir``; return all results.

    The folder's layout and reuse rules are :mod:`acquire_pymunk.experiments.folder`'s: an
    ``out_dir`` holding the same experiment with other agents is extended (its config lists both
    sets of agents, and its finished runs are kept).

    With ``save_agents`` every run also keeps its trained agent (``DIR/agents/<run>.npz``,
    written before its run file), and a finished run without one is run again.

    Raises:
        ConfigError: if ``out_dir`` holds a different experiment or world and ``force`` is false.
    """
    with writer_lock(out_dir):
        return _run_locked(config, out_dir, executor, force, command_line, save_agents)


def _run_locked(config, out_dir, executor, force, command_line, save_agents) -> list[RunResult]:
    folder = prepare_folder(config, out_dir, force=force, command_line=command_line)
    out, runs_dir = folder.path, folder.runs_dir
    # the runs start from the folder's own copies of the trained agents
    config = replace(config, init_from=folder.config.init_from, init_agent="")
    for stale in runs_dir.glob(".*.tmp"):  # left by a run killed while writing
        stale.unlink()
    done = set(set_aside_damaged(folder))
    if save_agents:  # a run is finished only with its agent
        done &= set_aside_damaged_agents(folder)
    # run index first, so an unfinished experiment holds whole sets of agents for its first runs
    classes = {k.name: agent_class(k.agent) for k in config.agents}
    watching = str(out / PROGRESS_DIR)
    tasks = [
        Task(config, folder.scenario, a, k, classes[a.name], save_agents, watching)
        for k in range(config.runs)
        for a in config.agents
    ]
    todo = [t for t in tasks if run_name(t.agent.name, t.run) not in done]
    if len(todo) < len(tasks):
        log.info(
            "resuming %s: %d of the %d runs asked for already finished",
            out, len(tasks) - len(todo), len(tasks),
        )  # fmt: skip
    executor = executor or LocalExecutor()
    if todo:
        warm_up(list(config.agents), folder.scenario, config.backend.value)
    bar = Progress(out, len(tasks), len(tasks) - len(todo), config.steps)
    finished: list[str] = []
    try:
        for result in executor.map_unordered(execute_run, todo):
            if result.agent_file is not None:
                path = agent_path(out, result.name)
                path.parent.mkdir(exist_ok=True)
                write_bytes_atomic(path, result.agent_file, fsync=True)
            save_run(result, runs_dir)
            finished.append(result.name)
            bar.finished(result)  # a line per run off a terminal, the bar on one
    finally:
        bar.close()
        record_finished(out, finished)
    results = load_results(out)
    write_tables(out, results, folder.scenario)
    return results
