"""A saved agent is data: every single edit of a saved file of every kind is refused in one line
or loads and runs on, never a signal, a hang or a side effect (``agent_fuzz`` has the edits)."""

from __future__ import annotations

import os
import queue
import subprocess
import sys
import threading
from collections import Counter
from pathlib import Path

from tests import agent_fuzz

HERE = Path(__file__).parent
WORKERS = 2
FIRST_LINE_S = 120.0
"""The first mutation may wait for the kernels to compile."""
LINE_S = 30.0
MAX_RESTARTS = 20
"""A worker that dies this often is broken, not a file: the test stops and fails."""


def _lines(proc: subprocess.Popen, out: queue.Queue) -> None:
    assert proc.stdout is not None
    for line in proc.stdout:
        out.put(line.rstrip("\n"))
    out.put(None)  # the worker's output ended


def _run_worker(folder: Path, start: int, stride: int, results: dict, failures: list) -> None:
    """Run one worker from ``start``; a signal or a hang is a failure of the mutation it was
    trying, and the worker goes on from the next."""
    for _ in range(MAX_RESTARTS):
        proc = subprocess.Popen(
            [sys.executable, str(HERE / "agent_fuzz.py"), str(folder), str(start), str(stride)],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=folder,
            env={**os.environ, "PYTHONPATH": str(HERE)},
        )  # fmt: skip
        lines: queue.Queue = queue.Queue()
        threading.Thread(target=_lines, args=(proc, lines), daemon=True).start()
        trying, wait = None, FIRST_LINE_S
        while True:
            try:
                line = lines.get(timeout=wait)
            except queue.Empty:
                proc.kill()
                failures.append((trying, "hung"))
                break
            if line is None or line == "done":
                break
            if line.startswith("begin "):
                trying, wait = int(line.split()[1]), LINE_S
            elif line[:1].isdigit():
                i, label, outcome = line.split("\t", 2)
                results[int(i)] = (label, outcome)
                trying = None
            else:
                failures.append((trying, line))
        code = proc.wait()
        if trying is None:
            if code != 0:
                failures.append(("worker", f"exited {code} between mutations"))
            return
        if code != 0:
            failures.append((trying, f"worker died with {code}"))
        start = trying + stride
    failures.append(("worker", f"restarted {MAX_RESTARTS} times: stopped"))


def test_every_edit_of_every_kinds_file_is_refused_in_one_line_or_runs(tmp_path):
    folder = tmp_path / "agents"
    agent_fuzz.build_agents(folder)
    canary = tmp_path / "canary"
    canary.write_text("still here")
    before = sorted(p.name for p in tmp_path.iterdir())
    results: dict[int, tuple[str, str]] = {}
    failures: list = []
    threads = [
        threading.Thread(target=_run_worker, args=(folder, w, WORKERS, results, failures))
        for w in range(WORKERS)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    bad = [(i, *results[i]) for i in sorted(results) if results[i][1] not in
           ("refused", "ran", "refused-late")]  # fmt: skip
    assert not failures and not bad, (failures, bad[:20])
    outcomes = Counter(outcome for _, outcome in results.values())
    assert outcomes["refused"] > 1000 and outcomes["ran"] > 200, outcomes
    assert canary.read_text() == "still here"
    assert sorted(p.name for p in tmp_path.iterdir()) == before
