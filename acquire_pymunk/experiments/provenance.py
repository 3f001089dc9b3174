"""Provenance of an experiment folder: which code, on which machine, from which command line.

``DIR/provenance.json`` holds the newest invocation's record at the top level and every earlier one
under ``history``, so a folder extended over several sessions says which runs each wrote.
"""

from __future__ import annotations

import json
import logging
import platform
import subprocess
import sys
from collections.abc import Sequence
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

from acquire_pymunk._version import package_version

__all__ = ["PROVENANCE_KEYS", "git_commit", "package_version", "provenance_record"]

_DEPENDENCIES = ("numpy", "scipy", "pymunk", "numba", "gymnasium", "matplotlib")

PROVENANCE_KEYS = (
    "package_version", "git_commit", "git_dirty", "python", *_DEPENDENCIES, "platform",
    "command_line", "started_at",
)  # fmt: skip
"""The keys of one invocation's record."""


def _git(*args: str) -> str | None:
    source = Path(__file__).resolve().parent
    try:
        done = subprocess.run(
            ["git", "-C", str(source), *args],
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def git_commit() -> tuple[str | None, bool | None]:
    """The commit of the checkout this package runs from, and whether its tree has changes.

    ``(None, None)`` outside a git checkout (an installed wheel).
    """
    top = _git("rev-parse", "--show-toplevel")
    if top is None or not (Path(top) / "acquire_pymunk").is_dir():
        return None, None
    commit = _git("rev-parse", "HEAD")
    status = _git("status", "--porcelain", "--untracked-files=no")
    return commit, (bool(status) if status is not None else None)


def _version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def provenance_record(command_line: Sequence[str] | None = None) -> dict[str, Any]:
    """This invocation's record (:data:`PROVENANCE_KEYS`); ``command_line`` defaults to argv."""
    commit, dirty = git_commit()
    record: dict[str, Any] = {
        "package_version": package_version(),
        "git_commit": commit,
        "git_dirty": dirty,
        "python": platform.python_version(),
    }
    record.update({name: _version(name) for name in _DEPENDENCIES})
    record["platform"] = platform.platform()
    record["command_line"] = list(sys.argv if command_line is None else command_line)
    record["started_at"] = datetime.now(UTC).isoformat(timespec="seconds")
    return record


def read_provenance(path: Path) -> dict[str, Any] | None:
    """The document in ``path``, or None if there is none or it is unreadable (damaged, not
    UTF-8, nested too deep: a new record starts its history afresh, with a warning)."""
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError) as err:
        data = f"{type(err).__name__}"
    if not isinstance(data, dict):
        logging.getLogger("acquire_pymunk").warning(
            "%s is unreadable (%s): its history is not kept", path, str(data)[:40]
        )
        return None
    return data
