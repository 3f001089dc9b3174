"""What a running experiment says: a notice while the kernels compile, and progress within runs.

A cold cache compiles the kernels once (about 30 s), in the parent, before any run starts: a
warning says so, the workers then load them from the cache, and no run's steps/s includes the
compilation. Each run writes how many steps it has done to ``DIR/.progress/<run>`` every
:data:`EVERY` steps; on a terminal the bar (on stderr) counts those steps, and where standard
output is not a terminal (a pipe, ``nohup``) it gets one line per finished run.
"""

from __future__ import annotations

import contextlib
import logging
import shutil
import sys
import threading
import time
from pathlib import Path
from typing import Any

__all__ = ["EVERY", "PROGRESS_DIR", "Progress", "step_reporter", "warm_up"]

log = logging.getLogger("acquire_pymunk")

PROGRESS_DIR = ".progress"
EVERY = 50_000
"""Steps between a run's reports of its progress."""
_WARM_STEPS = 400


def _cold() -> bool:
    from acquire_pymunk._compiled import cache_dir

    folder = cache_dir()
    return folder is None or not any(folder.rglob("*.nbi"))


def warm_up(kinds: list, scenario: Any, backend: str) -> None:
    """Compile the kernels once, here, when the cache is cold (with a one-line notice): a short
    run of every agent kind in the world."""
    if not _cold():
        return
    from acquire_pymunk.env import ForagingEnv
    from acquire_pymunk.learning.run import run_agent

    log.warning("compiling the kernels once (about 30 s; later runs load them from the cache)")
    t0 = time.perf_counter()
    for kind in kinds:
        env = ForagingEnv(scenario, backend=backend)
        run_agent(env, kind.build(env), _WARM_STEPS, 0)
    log.warning("kernels compiled in %.0f s", time.perf_counter() - t0)


def step_reporter(folder: str, name: str):
    """A ``run_agent`` progress callback writing the run's steps to ``folder/name`` (where a
    worker cannot write there, e.g. on another machine, it says nothing)."""
    path = Path(folder) / name

    def report(steps: int) -> None:
        with contextlib.suppress(OSError):
            path.write_text(str(steps))

    return report


class Progress:
    """The experiment's progress: a bar on a terminal, a line per finished run elsewhere."""

    def __init__(self, out: Path, runs: int, done: int, steps: int) -> None:
        self.folder = out / PROGRESS_DIR
        shutil.rmtree(self.folder, ignore_errors=True)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.runs, self.done, self.steps = runs, done, steps
        self.bar = self._bar() if sys.stderr.isatty() else None
        self.lines = not sys.stdout.isatty()
        self._stop = threading.Event()
        self._poll = threading.Thread(target=self._watch, daemon=True)
        if self.bar is not None:
            self._poll.start()

    def _bar(self) -> Any:
        from tqdm import tqdm

        return tqdm(total=self.runs * self.steps, initial=self.done * self.steps, unit="step",
                    unit_scale=True, desc="runs")  # fmt: skip

    def _under_way(self) -> int:
        total = 0
        for p in self.folder.glob("*"):
            with contextlib.suppress(OSError, ValueError):
                total += int(p.read_text() or 0)
        return total

    def _watch(self) -> None:
        while not self._stop.wait(1.0):
            self._show()

    def _show(self) -> None:
        if self.bar is not None:
            self.bar.n = min(self.runs * self.steps, self.done * self.steps + self._under_way())
            self.bar.refresh()

    def finished(self, result: Any) -> None:
        """A run finished (its progress file goes)."""
        self.done += 1
        (self.folder / result.name).unlink(missing_ok=True)
        self._show()
        if self.lines:
            rate = result.steps / max(result.seconds, 1e-9)
            print(f"finished {result.name}: {result.total_reward:,.0f} food in {result.steps:,} "
                  f"steps ({rate:,.0f} steps/s); {self.done}/{self.runs} runs done",
                  flush=True)  # fmt: skip

    def close(self) -> None:
        self._stop.set()
        if self.bar is not None:
            self.bar.close()
        shutil.rmtree(self.folder, ignore_errors=True)
