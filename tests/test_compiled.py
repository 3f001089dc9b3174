"""The kernels' cache: an edit to any kernel module is seen by the next run, even when only a
callee in another module changed (numba alone keys a cached function on its own file)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import acquire_pymunk
from acquire_pymunk._compiled import KERNEL_SOURCES, kernel

PACKAGE = Path(acquire_pymunk.__file__).resolve().parent

# choice.greedy (choice.py) breaks a three-way tie by draws.integers (draws.py)
_PROBE = """
import json, numpy as np
from acquire_pymunk.learning.kernels import choice
from acquire_pymunk.learning.rng import RandomStream
s = RandomStream(3)
s.reserve()
ties = np.zeros(3, dtype=np.int64)
picks = [int(choice.greedy(np.ones(3), 3, s.raw, s.state, ties)) for _ in range(40)]
print(json.dumps({"picks": picks, "hits": sum(choice.greedy.stats.cache_hits.values())}))
"""


def _probe(root: Path, cache: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(root), "ACQUIRE_PYMUNK_CACHE_DIR": str(cache)}
    env.pop("NUMBA_DISABLE_JIT", None)
    done = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                          text=True, timeout=300, cwd=root)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout)


def test_an_edit_to_a_callee_in_another_module_reaches_the_next_run(tmp_path):
    root, cache = tmp_path / "src", tmp_path / "cache"
    shutil.copytree(PACKAGE, root / "acquire_pymunk", ignore=shutil.ignore_patterns("__pycache__"))
    first = _probe(root, cache)
    again = _probe(root, cache)
    assert again == {"picks": first["picks"], "hits": 1}  # the second run loads the cache
    assert len(set(first["picks"])) == 3
    draws = root / "acquire_pymunk" / "learning" / "kernels" / "draws.py"
    text = draws.read_text()
    assert "    return np.int64(m >> _S32)\n" in text
    draws.write_text(text.replace("    return np.int64(m >> _S32)\n", "    return np.int64(0)\n"))
    edited = _probe(root, cache)
    assert edited == {"picks": [0] * 40, "hits": 0}  # compiled afresh, with the edit
    assert len(list(cache.glob("kernels-*"))) == 2  # one folder per version of the sources


def test_a_kernel_outside_the_kernel_sources_is_refused():
    def stray(x):
        return x

    with pytest.raises(RuntimeError, match="KERNEL_SOURCES"):
        kernel(stray)
    assert all(path.is_file() for path in KERNEL_SOURCES)
