"""Whether the analytic backend uses its compiled kernels.

numba is a dependency. The learners' rules exist only as compiled kernels (``learning/_kernels``;
``NUMBA_DISABLE_JIT=1`` runs them interpreted). The analytic backend keeps its NumPy reference
(``geometry.WallSet``), which ``ACQUIRE_PYMUNK_KERNELS=numpy`` selects, e.g. to check a result.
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
    """Whether new analytic simulators use the compiled kernels."""
    return AVAILABLE and os.environ.get("ACQUIRE_PYMUNK_KERNELS", "numba") != "numpy"
