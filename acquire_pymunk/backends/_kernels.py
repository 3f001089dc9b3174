"""Compiled (numba) versions of the analytic backend's step and ray casts.

They perform the IEEE operations of :func:`acquire_pymunk.dynamics.step` and of
:class:`~acquire_pymunk.geometry.WallSet` in the same order, so that the trajectories are identical
(a test compares them step by step). Without numba, or with ``ACQUIRE_PYMUNK_KERNELS=numpy``, the
analytic backend runs the NumPy reference instead.
"""

from __future__ import annotations

import math

from acquire_pymunk._compiled import AVAILABLE, default_enabled

__all__ = ["AVAILABLE", "default_enabled"]

if AVAILABLE:
    import numba

    TWO_PI = 2.0 * math.pi

    @numba.njit(cache=True, nogil=True)
    def analytic_step(s, a, alpha, keep, max_speed, cap, radius, bx, by, dx, dy, len2):
        """One step of the dynamics on state ``s = [x, y, θ, v, θ̇]`` in place; True on collision."""
        x, y, theta, v, omega = s[0], s[1], s[2], s[3], s[4]
        nx = x + v * math.cos(theta)
        ny = y + v * math.sin(theta)
        theta = (theta + omega) % TWO_PI
        if theta >= TWO_PI:
            theta = 0.0
        s[2] = theta
        for k in range(bx.shape[0]):
            t = (dx[k] * (nx - bx[k]) + dy[k] * (ny - by[k])) / len2[k]
            t = min(max(t, 0.0), 1.0)
            ex = nx - (bx[k] + dx[k] * t)
            ey = ny - (by[k] + dy[k] * t)
            if math.sqrt(ex * ex + ey * ey) < radius:
                s[3] = 0.0
                s[4] = 0.0
                return True
        s[0] = nx
        s[1] = ny
        s[3] = min(max(keep * v + a, 0.0), max_speed)
        s[4] = min(max(keep * omega + alpha, -cap), cap)
        return False

    @numba.njit(cache=True, nogil=True)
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
