"""Who may write an experiment folder: the ``--out`` check and the one-writer lock."""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

from acquire_pymunk.errors import ConfigError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no lock
    fcntl = None  # type: ignore[assignment]

__all__ = ["LOCK_FILE", "check_out_dir", "make_folder", "writer_lock", "writer_of"]


LOCK_FILE = ".lock"
"""Held (an advisory ``flock``) by the one process that writes a folder; the lock goes with the
process, so a crashed or killed writer never leaves it stuck."""


def _open_lock(path: Path, flags: int) -> int:
    """The lock file's descriptor, never through a symbolic link planted at its name."""
    try:
        return os.open(path, flags | getattr(os, "O_NOFOLLOW", 0), 0o644)
    except OSError as err:
        raise ConfigError(
            "--out", str(path.parent), f"cannot use its {LOCK_FILE}: {err.strerror}"
        ) from None


@contextlib.contextmanager
def writer_lock(out_dir: str | Path) -> Iterator[None]:
    """Hold ``DIR/.lock`` while the block writes the folder; a second writer is refused. A
    folder created here and refused before anything else was written is removed again.

    Raises:
        ConfigError: if another process holds the folder.
    """
    out = check_out_dir(out_dir)
    created = not out.exists()
    make_folder(out, runs=False)
    if fcntl is None:  # pragma: no cover - not POSIX
        yield
        return
    path = out / LOCK_FILE
    fd = _locked(path)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield
    except BaseException:
        if created and [p.name for p in out.iterdir()] == [LOCK_FILE]:
            shutil.rmtree(out, ignore_errors=True)  # refused before anything was written
        raise
    finally:
        with contextlib.suppress(OSError):
            os.unlink(path)  # while still held: a writer that opened it retries (``_locked``)
        os.close(fd)  # releases the lock


def _locked(path: Path) -> int:
    """The lock file's descriptor, locked: the file that is at ``path`` when the lock is taken
    (a writer that ends removes it; one that opened it before then tries the new one).

    Raises:
        ConfigError: if another process holds it.
    """
    for _ in range(100):
        fd = _open_lock(path, os.O_RDWR | os.O_CREAT)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise ConfigError(
                "--out", str(path.parent), f"is being written by another run (pid {holder}); "
                "wait for it to finish, or use another --out",
            ) from None  # fmt: skip
        try:
            if os.fstat(fd).st_ino == os.stat(path, follow_symlinks=False).st_ino:
                return fd
        except FileNotFoundError:
            pass
        os.close(fd)  # removed (or replaced) by the writer that ended: take the new one
    raise ConfigError("--out", str(path.parent), f"its {LOCK_FILE} keeps changing")


def writer_of(out_dir: str | Path) -> str | None:
    """The pid of the process writing ``out_dir`` now, or None."""
    path = Path(out_dir) / LOCK_FILE
    if fcntl is None or not path.is_file() or path.is_symlink():
        return None
    fd = _open_lock(path, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
    finally:
        os.close(fd)
    return None


def check_out_dir(out_dir: str | Path) -> Path:
    """``out_dir`` as a Path, if it can be (or is) a folder; checked before anything runs.

    Raises:
        ConfigError: for an empty path, a path naming a file or device, or one under a file.
    """
    text = str(out_dir)
    if not text.strip():
        raise ConfigError("--out", text, "must name a folder")
    out = Path(text)
    if out.exists() and not out.is_dir():
        raise ConfigError("--out", text, "is a file, not a folder")
    for parent in out.absolute().parents:
        if parent.exists():
            if not parent.is_dir():
                raise ConfigError("--out", text, f"lies under {parent}, which is a file")
            break
    return out


def make_folder(out: Path, runs: bool = True) -> None:
    """Create ``out`` (and ``out/runs``), or a ConfigError saying why it cannot be."""
    check_out_dir(out)
    try:
        (out / "runs" if runs else out).mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError("--out", str(out), f"cannot create the folder: {err.strerror}") from None
