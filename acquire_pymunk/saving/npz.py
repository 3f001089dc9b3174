"""``.npz`` files that may come from anyone: every array's size, dtype and shape is read from its
header and checked before a byte of it is inflated, and nothing is ever unpickled.

A member that would inflate beyond :data:`MAX_ARRAY_BYTES`, a file whose arrays together would
exceed :data:`MAX_FILE_BYTES`, an object, structured or foreign-byte-order dtype, or a header
whose shape disagrees with the member's stored size is refused as :class:`NpzError`, whose
message is one line.

>>> import io
>>> buf = io.BytesIO(); np.savez(buf, x=np.arange(3)); buf.seek(0)
0
>>> read_npz(buf)["x"].tolist()
[0, 1, 2]
"""

from __future__ import annotations

import math
import zipfile
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

import numpy as np

__all__ = ["MAX_ARRAY_BYTES", "MAX_FILE_BYTES", "NpzError", "array_bytes", "read_npz"]

MAX_ARRAY_BYTES = 1 << 32
"""The largest array a file may hold (4 GiB inflated)."""
MAX_FILE_BYTES = 1 << 33
"""The most all arrays of a file may hold together (8 GiB inflated)."""
MAX_MEMBERS = 100_000
"""The most arrays one file may hold."""
_KINDS = "biufU"
"""Booleans, integers, floats and (for the run files' JSON) unicode strings."""

Check = Callable[[str, tuple[int, ...], np.dtype], None]
"""Called with each member's name, shape and dtype before it is read; raises to refuse it."""


class NpzError(ValueError):
    """A file that is not a readable ``.npz`` within the limits (the message says why)."""


def array_bytes(shape: tuple[int, ...], dtype: np.dtype) -> int:
    """What an array of ``shape`` and ``dtype`` holds, in bytes (exact: Python integers)."""
    return math.prod(int(s) for s in shape) * dtype.itemsize


def read_npz(
    source: str | Path | BinaryIO,
    names: tuple[str, ...] | None = None,
    check: Check | None = None,
    limit: int = MAX_ARRAY_BYTES,
) -> dict[str, np.ndarray]:
    """The arrays of an ``.npz`` (only ``names``, if given, and each of them must be there).

    Args:
        source: the file or an open binary stream.
        names: the members to read (without ``.npy``); default: every one.
        check: checks each member's shape and dtype before it is inflated.
        limit: the largest array allowed, in bytes.

    Raises:
        FileNotFoundError: for a missing file.
        NpzError: for anything else that is wrong with it.
    """
    try:
        with zipfile.ZipFile(source) as zf:
            members = _members(zf, names)
            headers = {k: _header(zf, info, limit) for k, info in members.items()}
            total = sum(array_bytes(h[0], h[1]) for h in headers.values())
            if total > MAX_FILE_BYTES:
                raise NpzError(
                    f"its arrays would take {total:,} bytes (at most {MAX_FILE_BYTES:,})"
                )
            if check is not None:
                for k, (shape, dtype, _, _) in headers.items():
                    check(k, shape, dtype)
            return {k: _array(zf, members[k], *headers[k]) for k in members}
    except (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, EOFError) as err:
        raise NpzError(f"is damaged ({type(err).__name__}: {err})") from None
    except (OSError, ValueError, KeyError, NotImplementedError, RuntimeError) as err:
        if isinstance(err, NpzError | FileNotFoundError):
            raise
        raise NpzError(f"is not readable ({type(err).__name__}: {err})") from None


def _members(zf: zipfile.ZipFile, names: tuple[str, ...] | None) -> dict[str, zipfile.ZipInfo]:
    infos = zf.infolist()
    if len(infos) > MAX_MEMBERS:
        raise NpzError(f"holds {len(infos):,} arrays (at most {MAX_MEMBERS:,})")
    found = {i.filename.removesuffix(".npy"): i for i in infos if i.filename.endswith(".npy")}
    if names is None:
        return found
    missing = [n for n in names if n not in found]
    if missing:
        raise NpzError(f"lacks {', '.join(missing)}")
    return {n: found[n] for n in names}


def _header(
    zf: zipfile.ZipFile, info: zipfile.ZipInfo, limit: int
) -> tuple[tuple[int, ...], np.dtype, bool, int]:
    """A member's shape, dtype, order and where its data starts, from its header alone, checked
    against its stored size."""
    name = info.filename
    if info.file_size > limit + 65_536:
        raise NpzError(f"{name} would inflate to {info.file_size:,} bytes (at most {limit:,})")
    with zf.open(info) as f:
        version = np.lib.format.read_magic(f)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
        elif version == (2, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(f)
        else:
            raise NpzError(f"{name} is in .npy format {version}, not 1.0 or 2.0")
        offset = f.tell()
    if dtype.hasobject or dtype.names is not None or dtype.kind not in _KINDS:
        raise NpzError(f"{name} has dtype {dtype.str!r}: only numbers, flags and text are read")
    if dtype.byteorder not in "=|<" or dtype.subdtype is not None:
        raise NpzError(f"{name} has dtype {dtype.str!r}, not a native one")
    size = array_bytes(shape, dtype)
    if size > limit:
        raise NpzError(f"{name} has shape {shape}: {size:,} bytes (at most {limit:,})")
    if offset + size != info.file_size:
        raise NpzError(f"{name} has shape {shape}, which its {info.file_size:,} bytes do not hold")
    return tuple(int(s) for s in shape), dtype, bool(fortran), offset


def _array(
    zf: zipfile.ZipFile,
    info: zipfile.ZipInfo,
    shape: tuple,
    dtype: np.dtype,
    fortran: bool,
    offset: int,
) -> np.ndarray:
    """A member's data, read straight into an array of its checked shape (one allocation)."""
    out = np.empty(shape, dtype=dtype, order="F" if fortran else "C")
    if not out.size:
        return out
    view = memoryview(out.reshape(-1, order="A")).cast("B")
    got = 0
    with zf.open(info) as f:
        f.read(offset)
        while got < out.nbytes:
            n = f.readinto(view[got:])
            if not n:
                raise NpzError(f"{info.filename} holds {got:,} of its {out.nbytes:,} bytes")
            got += n
    return out
