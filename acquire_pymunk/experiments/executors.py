"""Where runs execute: a local process pool or a Dask cluster, behind one ``map_unordered``.

The local pool starts its workers on purpose: ``spawn``, never a fork of a parent that may run
threads, and the worker's parent is the caller itself. Every worker dies with its parent,
whatever ends the parent, a SIGKILL included: the kernel's parent-death signal on Linux, and a
watchdog thread everywhere that notices when the worker is handed to another parent. A worker that dies is a one-line error naming the runs it may have
held; the runs already finished are kept by the caller.
"""

from __future__ import annotations

import contextlib
import logging
import math
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Protocol

from acquire_pymunk.errors import ConfigError, RunError

__all__ = [
    "DASK_PROTOCOLS",
    "START_METHOD",
    "DaskExecutor",
    "Executor",
    "LocalExecutor",
    "check_scheduler_address",
]

START_METHOD = "spawn"
"""How the local pool starts its workers (a forkserver would be their parent, not the caller)."""
WATCH_SECONDS = 1.0
"""How often a worker checks that its parent is alive."""


class Executor(Protocol):
    """Runs tasks and yields their results as they finish."""

    def map_unordered(self, fn: Callable[[Any], Any], tasks: list[Any]) -> Iterator[Any]:
        """Submit every task; yield results in completion order."""
        ...

    def close(self) -> None:
        """Release the executor's resources."""
        ...


def _die_with(parent: int) -> None:
    """Worker initializer: Ctrl-C is the parent's to handle; the worker ends with its parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:  # Linux: the kernel sends SIGKILL when the process that made this one dies
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass

    def watch() -> None:  # a dead parent's children go to another at once, zombie or not
        while True:
            time.sleep(WATCH_SECONDS)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _stop_workers(pool: ProcessPoolExecutor) -> None:
    """End a pool's worker processes now (the parent was interrupted or a run failed)."""
    terminate = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        process.terminate()


def _name(task: Any) -> str:
    agent = getattr(task, "agent", None)
    return f"{getattr(agent, 'name', agent)}-{getattr(task, 'run', '?')}"


class LocalExecutor:
    """A local process pool (``workers`` processes; ``workers == 1`` runs in this process).

    Args:
        workers: processes; default the CPU count.
    """

    def __init__(self, workers: int | None = None) -> None:
        self.workers = workers or os.cpu_count() or 1
        if self.workers < 1:
            raise ConfigError("--workers", workers, "must be at least 1")

    def map_unordered(self, fn: Callable[[Any], Any], tasks: list[Any]) -> Iterator[Any]:
        """Yield results as runs finish.

        If a run raises, the runs not yet started are cancelled, those already running are
        still yielded as they finish, and then the first error is raised (the same exception as
        with one worker). On Ctrl-C the workers are stopped at once.

        Raises:
            RunError: if a worker process died (killed, or out of memory), naming the runs that
                had not finished.
        """
        if self.workers == 1:
            for task in tasks:
                yield fn(task)
            return
        context = multiprocessing.get_context(START_METHOD)
        pool = ProcessPoolExecutor(
            self.workers, mp_context=context, initializer=_die_with, initargs=(os.getpid(),)
        )
        try:
            yield from self._collect(pool, [pool.submit(fn, task) for task in tasks], tasks)
        except BaseException:
            _stop_workers(pool)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)

    def _collect(self, pool: ProcessPoolExecutor, futures: list, tasks: list) -> Iterator[Any]:
        error: BaseException | None = None
        for future in as_completed(futures):
            if future.cancelled():
                continue
            failure = future.exception()
            if failure is None:
                yield future.result()
            elif isinstance(failure, BrokenProcessPool):
                lost = [_name(t) for t, f in zip(tasks, futures, strict=True) if not _finished(f)]
                raise RunError(
                    f"a worker process died (killed, or out of memory) while running one of "
                    f"{', '.join(lost[:6])}{' …' if len(lost) > 6 else ''}; the finished runs "
                    "are kept: run the same command again to resume"
                )
            elif error is None:
                error = failure
                for other in futures:
                    other.cancel()
        if error is not None:
            raise error

    def close(self) -> None:
        """Nothing to release: the pool lives only inside :meth:`map_unordered`."""


def _finished(future: Any) -> bool:
    return future.done() and not future.cancelled() and future.exception() is None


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
        timeout: seconds to wait for the scheduler to answer, and for a worker to be there.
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
        self.address, self.timeout = address, float(timeout)
        # a lost scheduler is this executor's one-line RunError, not also the client's log
        logging.getLogger("distributed.client").setLevel(logging.CRITICAL)
        self.client = self._connect(Client, address, timeout)
        try:
            self.client.wait_for_workers(1, timeout=timeout)
        except Exception:  # TimeoutError, or the scheduler went away
            self.client.close()
            raise ConfigError(
                "--scheduler", address, f"has no workers (none joined within {timeout:g} s); "
                f"start one with: dask worker {address}",
            ) from None  # fmt: skip

    @staticmethod
    def _connect(client: Any, address: str, timeout: float) -> Any:
        try:
            return client(address, timeout=timeout)
        except (OSError, TimeoutError) as err:
            raise ConfigError(
                "--scheduler",
                address,
                f"no Dask scheduler answered within {timeout:g} s ({type(err).__name__}); "
                "is it running? (--connect-timeout waits longer)",
            ) from None
        except Exception as err:  # a scheme this install cannot use (tls without certificates,
            # ucx without ucx-py, inproc from another process) …
            first = str(err).splitlines()[0] if str(err) else type(err).__name__
            raise ConfigError("--scheduler", address, f"cannot connect: {first}") from None

    def map_unordered(self, fn: Callable[[Any], Any], tasks: list[Any]) -> Iterator[Any]:
        """Yield results as runs finish on the cluster; a failed run cancels the rest.

        Raises:
            RunError: when the cluster has had no worker for ``timeout`` seconds, or the
                scheduler is gone, naming the runs left (the finished ones are kept).
        """
        from distributed import wait

        futures = {self.client.submit(fn, task, pure=False): task for task in tasks}
        pending, alone = set(futures), None
        try:
            while pending:
                try:
                    done, pending = wait(pending, timeout=0.5, return_when="FIRST_COMPLETED")
                except TimeoutError:
                    done = set()
                except Exception:  # the runs were cancelled under it: the scheduler is gone
                    raise self._lost("lost its scheduler", pending, futures) from None
                for future in done:
                    yield self._result(future, pending, futures)
                alone = self._check_workers(alone, pending, futures)
        except BaseException:
            with contextlib.suppress(Exception):
                self.client.cancel(list(futures))
            raise

    def _result(self, future: Any, pending: set, futures: dict) -> Any:
        """A finished run's result; a run cancelled under it: the scheduler is gone."""
        if future.status == "cancelled":
            raise self._lost("lost its scheduler", {future, *pending}, futures)
        return future.result()

    def _check_workers(self, alone: float | None, pending: set, futures: dict) -> float | None:
        """When the cluster first had no worker (None: it has one), or a RunError once it has
        had none for ``timeout`` seconds (Dask would wait for one for ever)."""
        if not pending:
            return None
        try:
            workers = len(self.client.scheduler_info(n_workers=-1).get("workers", {}))
        except Exception:  # the scheduler does not answer
            raise self._lost("lost its scheduler", pending, futures) from None
        if workers:
            return None
        now = time.monotonic()
        if alone is not None and now - alone > self.timeout:
            raise self._lost(f"has had no worker for {self.timeout:g} s", pending, futures)
        return alone if alone is not None else now

    def _lost(self, what: str, pending: set, futures: dict) -> RunError:
        left = sorted(_name(futures[f]) for f in pending)
        return RunError(
            f"the Dask cluster at {self.address} {what} while running "
            f"{', '.join(left[:6])}{' …' if len(left) > 6 else ''}; the finished runs are "
            "kept: run the same command again to resume"
        )

    def close(self) -> None:
        """Disconnect from the scheduler."""
        self.client.close()
