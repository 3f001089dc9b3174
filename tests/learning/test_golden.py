"""Golden digests pin each agent kind's behaviour (rewards, the running-macro trace, the weights);
an interpreted run (``NUMBA_DISABLE_JIT=1``) equals the compiled one.

The digests were computed before the learners' Python copies were removed, and have held since
through every change that was meant to keep behaviour: the levers that left the package, the
kernel's split by concern, the agents as whole configurations. Update ``golden.json`` (``python
-m tests.learning.golden``) only for an intended change of behaviour, and say so in the commit.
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


def test_the_primitive_kind_runs_as_with_the_papers_macro_settings():
    """The primitive learner never reads the macros' settings: the registered kind (the defaults)
    and the golden case (the paper's) differ only in the shape of the empty macro table."""
    from acquire_pymunk.experiments import agent_kind

    ours = golden.digests("primitive", kind=agent_kind("primitive"))
    expected = json.loads(golden.GOLDEN.read_text())["primitive"]
    assert {k: v for k, v in ours.items() if k != "macro_weights"} == {
        k: v for k, v in expected.items() if k != "macro_weights"
    }


_SHORT = (
    "import json, sys\n"
    "from tests.learning import golden\n"
    "cases = ('doorway-paper', 'acquire-paper', 'doorway')\n"
    "print(json.dumps({c: golden.digests(c, 1500) for c in cases}))\n"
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
    assert runs["compiled"]["doorway-paper"]["executions"] != [0, 0]  # the macros did run
    assert runs["compiled"]["doorway"]["executions"] != [0, 0]


def test_every_registered_kind_has_a_golden_case():
    from acquire_pymunk.experiments.registry import AGENT_KINDS

    pinned = {kind for _, kind in golden.CASES.values() if not kind.endswith(".toml")}
    assert set(AGENT_KINDS) <= pinned, sorted(set(AGENT_KINDS) - pinned)
