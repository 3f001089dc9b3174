"""How the package compiles its kernels: ``kernel`` is ``numba.njit`` with the package's cache.

numba keys a cached function on its own source file only, so an edit to a function that it calls in
another file would go unseen and a stale machine code would run. Here every kernel is cached in a
folder named after a digest of all the files kernels are compiled from (:data:`KERNEL_SOURCES`):
an edit to any of them starts a fresh cache. A kernel defined in another file is refused at import.

The cache lives in ``$ACQUIRE_PYMUNK_CACHE_DIR``, else ``$NUMBA_CACHE_DIR/acquire_pymunk``, else the
user's cache folder (``$XDG_CACHE_HOME`` or ``~/.cache``). With no writable place the kernels are
compiled in memory (slower to start, the same results), and a warning says so once.

The analytic backend keeps a NumPy reference (``geometry.WallSet``) that
``ACQUIRE_PYMUNK_KERNELS=numpy`` selects; the learners' rules exist only as kernels
(``NUMBA_DISABLE_JIT=1`` runs them interpreted, for debugging).
"""

from __future__ import annotations

import contextlib
import hashlib
import inspect
import logging
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba
from numba.core.caching import FunctionCache

__all__ = ["KERNEL_SOURCES", "cache_dir", "default_enabled", "flat_entry", "kernel"]

log = logging.getLogger("acquire_pymunk")

_PACKAGE = Path(__file__).resolve().parent
KERNEL_SOURCES: tuple[Path, ...] = (
    Path(__file__).resolve(),  # flat_entry generates code, with the options kernels compile under
    *sorted((_PACKAGE / "learning" / "kernels").glob("*.py")),
    _PACKAGE / "backends" / "_chipmunk.py",
    _PACKAGE / "backends" / "_kernels.py",
    _PACKAGE / "_rooms.py",
    _PACKAGE / "_world.py",
    _PACKAGE / "dynamics.py",
)
"""Every file a kernel is compiled from: their digest names the cache folder."""


def _digest() -> str:
    h = hashlib.sha256(numba.__version__.encode())
    for path in KERNEL_SOURCES:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError:
        return False
    return True


def _find_cache_dir() -> Path | None:
    env = os.environ
    if env.get("ACQUIRE_PYMUNK_CACHE_DIR"):
        base = Path(env["ACQUIRE_PYMUNK_CACHE_DIR"])
    elif env.get("NUMBA_CACHE_DIR"):
        base = Path(env["NUMBA_CACHE_DIR"]) / "acquire_pymunk"
    else:
        home = env.get("XDG_CACHE_HOME") or (Path.home() / ".cache" if env.get("HOME") else None)
        if home is None:
            return None
        base = Path(home) / "acquire_pymunk"
    folder = base / f"kernels-{_digest()}"
    if not _writable(folder):
        return None
    _prune(base, folder)
    return folder


class _Cache(FunctionCache):
    """numba's cache of one kernel, where an entry that does not read back (empty, truncated,
    damaged inside: numba would raise at every call until it was deleted by hand) is a miss: its
    index is written afresh and the kernel compiled again, once."""

    def load_overload(self, sig: Any, target_context: Any) -> Any:
        try:
            return super().load_overload(sig, target_context)
        except Exception as err:  # any unpickling error; numba raises none of its own here
            log.warning("a damaged kernel cache entry (%s: %.60s) of %s: compiling it again",
                        type(err).__name__, err, self._name)  # fmt: skip
            with contextlib.suppress(OSError):
                self.flush()
            return None


_WARNED = "ACQUIRE_PYMUNK_NO_CACHE_WARNED"
"""Set once the "no writable cache" warning is given, so that a run's workers do not repeat it."""
KEEP = 8
"""Cache folders kept: those of the sources' latest versions (an edit makes a new one)."""


def _prune(base: Path, current: Path) -> None:
    """Mark ``current`` as used and remove all but the :data:`KEEP` most recently used."""
    try:
        os.utime(current)
        folders = sorted(base.glob("kernels-*"), key=lambda p: p.stat().st_mtime, reverse=True)
        for old in folders[KEEP:]:
            shutil.rmtree(old, ignore_errors=True)
    except OSError:  # another process pruned first
        pass


_CACHE_DIR = _find_cache_dir()
if _CACHE_DIR is None and not os.environ.get(_WARNED):
    log.warning("no writable cache folder for the compiled kernels: compiling them in memory")
    os.environ[_WARNED] = "1"  # worker processes inherit it: the warning is said once


def cache_dir() -> Path | None:
    """The folder the kernels are cached in (``None``: compiled in memory)."""
    return _CACHE_DIR


def kernel(fn: Callable[..., Any] | None = None, **options: Any) -> Any:
    """``numba.njit(cache=True, nogil=True, _nrt=False, **options)`` with the package's cache.

    Without numba's runtime (``_nrt=False``) compiled code neither allocates arrays nor counts
    references to them: every array a kernel touches is one its caller passed (a kernel returns
    only such arrays), and a step no longer spends half its time on the atomic reference counts
    of the records' arrays. Every kernel compiles this way, so that a kernel called both from
    Python and from another kernel has one compiled form.

    Usable bare (``@kernel``) or with options (``@kernel(inline="always")``).

    Raises:
        RuntimeError: for a function defined outside :data:`KERNEL_SOURCES` (its edits would not
            reach the cache).
    """
    if fn is None:
        return lambda f: kernel(f, **options)
    source = Path(inspect.getfile(fn)).resolve()
    if source not in KERNEL_SOURCES:
        raise RuntimeError(f"{fn.__qualname__}: a kernel must live in KERNEL_SOURCES, not {source}")
    options = {"nogil": True, "_nrt": False, **options}
    if _CACHE_DIR is None:
        return numba.njit(**options)(fn)
    saved = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(_CACHE_DIR)  # read once, when the dispatcher's cache is made
    try:
        dispatcher = numba.njit(cache=True, **options)(fn)
        dispatcher._cache = _Cache(fn)
        return dispatcher
    finally:
        numba.config.CACHE_DIR = saved


def flat_entry(
    filename: str, module: str, name: str, lead: str, target: Callable[..., Any], *records: type
) -> Any:
    """A kernel ``name(lead..., <every array of records>)`` that calls ``target(lead...,
    *records)`` with the records rebuilt in compiled code.

    numba's dispatcher unboxes array arguments in C but tuples in Python (a record passed whole
    costs microseconds per call), so Python passes the records' arrays one by one, in field order
    (``tuple(a for record in records for a in record)``). The parameter list is generated from
    the records' fields, so it cannot drift from them; ``filename`` (a kernel source) is where
    the generated code claims to live, so that numba caches it with that file's kernels.

    Args:
        filename, module: the calling kernel source's ``__file__`` and ``__name__``.
        name: the entry point's name.
        lead: its leading parameters (``"a, b"``, or ``""``).
        target: the kernel it calls.
        records: the NamedTuple types of the records ``target`` takes after ``lead``.
    """
    params, rebuilt = [], []
    for i, rec in enumerate(records):
        fields = [f"r{i}_{f}" for f in rec._fields]
        params += fields
        rebuilt.append(f"{rec.__name__}({', '.join(fields)})")
    head = ", ".join([*([lead] if lead else []), *params])
    call = ", ".join([*([lead] if lead else []), *rebuilt])
    source = f"def {name}({head}):\n    return {target.__name__}({call})\n"
    namespace: dict[str, Any] = {"__name__": module, target.__name__: target}
    namespace.update({rec.__name__: rec for rec in records})
    exec(compile(source, filename, "exec"), namespace)
    return kernel(namespace[name])


def default_enabled() -> bool:
    """Whether new analytic simulators use the compiled kernels."""
    return os.environ.get("ACQUIRE_PYMUNK_KERNELS", "numba") != "numpy"
