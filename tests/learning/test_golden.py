"""Golden digests pin each agent kind's behaviour (rewards, the running-macro trace, the weights);
an interpreted run (``NUMBA_DISABLE_JIT=1``) equals the compiled one.

The paper-configuration digests were computed on the commit before the experiment-folder and
agent-registry work of 2026-12-13 and again after it, and after issue 12's levers: identical. The
``-improved`` cases pin the default configuration (issue 12), and those named in ``golden.KINDS``
the agent kinds of rounds 6-9 whose runs the README publishes. Round 10 changed the defaults
without changing a digest: the old default cases are the ``*-interrupt`` kinds now, and the new
default cases have the digests of ``acquire-early-near`` and ``doorway-joint-replay``. Update ``golden.json`` (``python -m
tests.learning.golden``) only for an intended change of behaviour, and say so in the commit.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.learning import golden

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("case", sorted(golden.CASES))
def test_each_agent_kind_matches_its_golden_digests(case):
    expected = json.loads(golden.GOLDEN.read_text())[case]
    assert golden.digests(case) == expected


_SHORT = (
    "import json, sys\n"
    "from tests.learning import golden\n"
    "golden.CASES = {'doorway': (1500, {}), 'acquire-paper': (1500, {'filter': 'paper'}),\n"
    "                'doorway-improved': (1500, {})}\n"
    "print(json.dumps({c: golden.digests(c) for c in golden.CASES}))\n"
)


def test_an_interpreted_run_equals_the_compiled_one():
    runs = {}
    for mode, extra in (("compiled", {}), ("interpreted", {"NUMBA_DISABLE_JIT": "1"})):
        done = subprocess.run(
            [sys.executable, "-W", "ignore::RuntimeWarning", "-c", _SHORT],
            cwd=ROOT, env={**os.environ, **extra}, capture_output=True, text=True, timeout=300,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr[-2000:]
        runs[mode] = json.loads(done.stdout)
    assert runs["interpreted"] == runs["compiled"]
    assert runs["compiled"]["doorway"]["executions"] != [0, 0]  # the macros did run
    assert runs["compiled"]["doorway-improved"]["executions"] != [0, 0]
