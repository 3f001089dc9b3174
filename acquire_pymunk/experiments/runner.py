"""Running experiments: runs are pure tasks ``(config, agent, k) -> RunResult`` on an executor.

Executors: :class:`LocalExecutor` (a process pool; in this process for one worker) and
:class:`DaskExecutor` (a Dask distributed cluster), behind one ``map_unordered`` interface.
:func:`run_experiment` skips runs already on disk, writes each finished run atomically, and refuses
an output folder that holds a different experiment.
"""

from __future__ import annotations

import logging
import math
import os
import signal
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any, NamedTuple, Protocol

import numpy as np

from acquire_pymunk.discovery.inverse import SubgoalMap
from acquire_pymunk.env import ForagingEnv
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments.agent_file import resolve_agent
from acquire_pymunk.experiments.config import ExperimentConfig
from acquire_pymunk.experiments.folder import (
    open_folder,
    prepare_folder,
    read_runs,
    record_finished,
    set_aside_damaged,
)
from acquire_pymunk.experiments.registry import AgentClass, AgentKind, agent_class
from acquire_pymunk.experiments.results import (
    RunResult,
    run_name,
    save_run,
    write_tables,
)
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
    config, scenario, kind, k, cls = task
    cls = cls or agent_class(kind.agent)
    seed = run_seed(config.seed, k)
    env = ForagingEnv(scenario, backend=config.backend)
    agent = cls.build(env, kind)
    smap = SubgoalMap(env.scenario)
    observers = [smap] if cls.records_subgoals else []
    t0 = time.perf_counter()
    rec = run_agent(env, agent, config.steps, seed, observers=observers)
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
    )


class Executor(Protocol):
    """Runs tasks and yields their results as they finish."""

    def map_unordered(
        self, fn: Callable[[Task], RunResult], tasks: list[Task]
    ) -> Iterator[RunResult]:
        """Submit every task; yield results in completion order."""
        ...

    def close(self) -> None:
        """Release the executor's resources."""
        ...


def _ignore_interrupts() -> None:
    """Worker initializer: Ctrl-C is the parent's to handle (workers would print tracebacks)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """End a pool's worker processes now (the parent was interrupted or a run failed)."""
    terminate = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        process.terminate()


class LocalExecutor:
    """A local process pool (``workers`` processes; ``workers == 1`` runs in this process).

    Args:
        workers: processes; default the CPU count.
    """

    def __init__(self, workers: int | None = None) -> None:
        self.workers = workers or os.cpu_count() or 1
        if self.workers < 1:
            raise ConfigError("--workers", workers, "must be at least 1")

    def map_unordered(
        self, fn: Callable[[Task], RunResult], tasks: list[Task]
    ) -> Iterator[RunResult]:
        """Yield results as runs finish.

        If a run raises, the runs not yet started are cancelled, those already running are
        still yielded as they finish, and then the first error is raised (the same exception as
        with one worker). On Ctrl-C the workers are stopped at once.
        """
        if self.workers == 1:
            for task in tasks:
                yield fn(task)
            return
        pool = ProcessPoolExecutor(self.workers, initializer=_ignore_interrupts)
        try:
            futures = [pool.submit(fn, task) for task in tasks]
            error: BaseException | None = None
            for future in as_completed(futures):
                if future.cancelled():
                    continue
                failure = future.exception()
                if failure is None:
                    yield future.result()
                elif error is None:
                    error = failure
                    for other in futures:
                        other.cancel()
            if error is not None:
                raise error
        except BaseException:
            _stop_workers(pool)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)

    def close(self) -> None:
        """Nothing to release: the pool lives only inside :meth:`map_unordered`."""


DASK_PROTOCOLS = ("tcp", "tls", "inproc", "ucx", "ws", "wss")
"""Address schemes a Dask scheduler listens on."""


def check_scheduler_address(address: str) -> str:
    """``address`` if it reads as ``PROTOCOL://HOST:PORT`` (``tcp://10.0.0.5:8786``).

    Raises:
        ConfigError: naming the address and the expected form.
    """
    from urllib.parse import urlsplit

    expected = "must look like tcp://HOST:PORT"
    try:
        parts = urlsplit(address)
        port = parts.port
    except ValueError:
        raise ConfigError("--scheduler", address, f"{expected} (bad port)") from None
    if parts.scheme not in DASK_PROTOCOLS:
        raise ConfigError(
            "--scheduler", address, f"{expected}; protocols: {', '.join(DASK_PROTOCOLS)}"
        )
    if parts.scheme != "inproc" and (not parts.hostname or port is None):
        raise ConfigError("--scheduler", address, expected)
    return address


class DaskExecutor:
    """Runs on a Dask distributed cluster (``pip install 'acquire_pymunk[dask]'``).

    Args:
        address: the scheduler, ``tcp://HOST:PORT``; default ``$DASK_SCHEDULER_ADDRESS``.
        timeout: seconds to wait for the scheduler to answer.
    """

    def __init__(self, address: str | None = None, timeout: float = 10.0) -> None:
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - depends on the install
            raise ConfigError(
                "--scheduler",
                address,
                "the Dask backend needs the extra: pip install 'acquire_pymunk[dask]'",
            ) from None
        address = address or os.environ.get("DASK_SCHEDULER_ADDRESS")
        if not address:
            raise ConfigError(
                "--scheduler", address, "give --scheduler tcp://HOST:PORT or DASK_SCHEDULER_ADDRESS"
            )
        if not (isinstance(timeout, int | float) and 0 < timeout < math.inf):
            raise ConfigError("--connect-timeout", timeout, "must be a positive number of seconds")
        check_scheduler_address(address)
        try:
            self.client = Client(address, timeout=timeout)
        except (OSError, TimeoutError) as err:
            raise ConfigError(
                "--scheduler",
                address,
                f"no Dask scheduler answered within {timeout:g} s ({type(err).__name__}); "
                "is it running? (--connect-timeout waits longer)",
            ) from None

    def map_unordered(
        self, fn: Callable[[Task], RunResult], tasks: list[Task]
    ) -> Iterator[RunResult]:
        """Yield results as runs finish on the cluster; a failed run cancels the rest."""
        from distributed import as_completed as dask_as_completed

        futures = [self.client.submit(fn, task, pure=False) for task in tasks]
        try:
            for future in dask_as_completed(futures):
                yield future.result()
        except BaseException:
            self.client.cancel(futures)
            raise

    def close(self) -> None:
        """Disconnect from the scheduler."""
        self.client.close()


def load_results(out_dir: str | Path) -> list[RunResult]:
    """Every finished run of the experiment in ``out_dir``, sorted by name.

    Damaged run files are skipped with a warning.

    Raises:
        ConfigError: if ``out_dir`` is no experiment folder or holds a run of another experiment.
    """
    runs = read_runs(open_folder(out_dir))
    return sorted(runs, key=lambda r: r.name)


def _progress(total: int, initial: int) -> Any:
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return None
    return tqdm(
        total=total,
        initial=initial,
        unit="step",
        unit_scale=True,
        disable=not sys.stderr.isatty(),
        desc="runs",
    )


def run_experiment(
    config: ExperimentConfig,
    out_dir: str | Path,
    executor: Executor | None = None,
    *,
    force: bool = False,
    command_line: Sequence[str] | None = None,
) -> list[RunResult]:
    """Run every ``(agent, k)`` of ``config`` not yet in ``out_dir``; return all results.

    The folder's layout and reuse rules are :mod:`acquire_pymunk.experiments.folder`'s: an
    ``out_dir`` holding the same experiment with other agents is extended (its config lists both
    sets of agents, and its finished runs are kept).

    Raises:
        ConfigError: if ``out_dir`` holds a different experiment or world and ``force`` is false.
    """
    folder = prepare_folder(config, out_dir, force=force, command_line=command_line)
    out, runs_dir = folder.path, folder.runs_dir
    for stale in runs_dir.glob(".*.tmp"):  # left by a run killed while writing
        stale.unlink()
    done = set(set_aside_damaged(folder))
    # run index first, so an unfinished experiment holds whole sets of agents for its first runs
    classes = {k.name: agent_class(k.agent) for k in config.agents}
    tasks = [
        Task(config, folder.scenario, a, k, classes[a.name])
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
    bar = _progress(len(tasks) * config.steps, (len(tasks) - len(todo)) * config.steps)
    finished: list[str] = []
    try:
        for result in executor.map_unordered(execute_run, todo):
            save_run(result, runs_dir)
            finished.append(result.name)
            log.info(
                "finished %s: reward %.0f in %d steps (%.0f steps/s)",
                result.name, result.total_reward, result.steps, result.steps / max(result.seconds, 1e-9),
            )  # fmt: skip
            if bar is not None:
                bar.update(config.steps)
    finally:
        if bar is not None:
            bar.close()
        record_finished(out, finished)
    results = load_results(out)
    write_tables(out, results, folder.scenario)
    return results
