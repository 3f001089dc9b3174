"""Compiled (numba) versions of the analytic backend's step and ray casts.

The step compiles the dynamics' own pure functions (:func:`~acquire_pymunk.dynamics.propose_position`,
:func:`~acquire_pymunk.dynamics.wrap_heading`, :func:`~acquire_pymunk.dynamics.capped_speeds`), and
the wall test performs the IEEE operations of :class:`~acquire_pymunk.geometry.WallSet` in the same
order, so that the trajectories are identical (a test compares them step by step). With
``ACQUIRE_PYMUNK_KERNELS=numpy`` the analytic backend runs the NumPy reference instead.
"""

from __future__ import annotations

import math

from acquire_pymunk import dynamics
from acquire_pymunk._compiled import default_enabled, kernel

__all__ = ["analytic_step", "cast_rays", "default_enabled"]

_propose = kernel(dynamics.propose_position)
_wrap = kernel(dynamics.wrap_heading)
_speeds = kernel(dynamics.capped_speeds)
_settle = kernel(dynamics.settle)


@kernel
def analytic_step(s, a, alpha, keep, max_speed, cap, radius, bx, by, dx, dy, len2):
    """One step of the dynamics on state ``s = [x, y, θ, v, θ̇]`` in place; True on collision."""
    x, y, theta, v, omega = s[0], s[1], s[2], s[3], s[4]
    nx, ny = _propose(x, y, theta, v)
    s[2] = _wrap(theta + omega)
    hit = False
    for k in range(bx.shape[0]):
        t = (dx[k] * (nx - bx[k]) + dy[k] * (ny - by[k])) / len2[k]
        t = min(max(t, 0.0), 1.0)
        ex = nx - (bx[k] + dx[k] * t)
        ey = ny - (by[k] + dy[k] * t)
        if math.sqrt(ex * ex + ey * ey) < radius:
            hit = True
            break
    nv, nw = _speeds(v, omega, a, alpha, keep, max_speed, cap)
    s[0], s[1], s[3], s[4] = _settle(x, y, nx, ny, nv, nw, hit)
    return hit


@kernel
def cast_rays(px, py, angles, max_range, ax, ay, ex, ey, out):
    """Distance to the nearest wall along each ray from ``(px, py)``, capped at ``max_range``."""
    for i in range(angles.shape[0]):
        dx = math.cos(angles[i])
        dy = math.sin(angles[i])
        best = math.inf
        for k in range(ax.shape[0]):
            denom = dx * ey[k] - dy * ex[k]
            if denom == 0.0:
                continue
            wx = ax[k] - px
            wy = ay[k] - py
            t = (wx * ey[k] - wy * ex[k]) / denom
            u = (wx * dy - wy * dx) / denom
            if t >= 0.0 and u >= 0.0 and u <= 1.0 and t < best:
                best = t
        out[i] = min(best, max_range)
    return out
