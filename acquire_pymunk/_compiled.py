"""Whether the compiled (numba) kernels are used: one switch for the backends and the learners.

numba is a dependency, but every kernel has a NumPy/Python reference it is tested against, and
``ACQUIRE_PYMUNK_KERNELS=numpy`` selects the references everywhere (e.g. to check a result).
"""

from __future__ import annotations

import os

__all__ = ["AVAILABLE", "default_enabled"]

try:
    import numba  # noqa: F401

    AVAILABLE = True
except ImportError:  # pragma: no cover - numba is a dependency, but the code runs without it
    AVAILABLE = False


def default_enabled() -> bool:
    """Whether new simulators, coders, value tables and macro banks use the compiled kernels."""
    return AVAILABLE and os.environ.get("ACQUIRE_PYMUNK_KERNELS", "numba") != "numpy"
