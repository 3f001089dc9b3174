"""Chipmunk called from compiled code: the Pymunk backend's step and sonar queries as kernels.

Pymunk owns the space, its bodies and shapes; the kernels call the same Chipmunk functions as the
simulator's direct path (``cpBodySetVelocity``, ``cpSpaceStep``, ``cpSpacePointQueryNearest``,
``cpSpaceSegmentQueryFirst``, ...) at the addresses Pymunk's cffi module gives, held in an int64
array (:func:`bind`) so that the compiled code is cached like any other kernel.

Structs passed by value follow the platform's C convention, which the calls spell out: a
``cpVect`` as two doubles, a ``cpShapeFilter`` (``uintptr_t group; uint32 categories, mask``) as
two 64-bit integers (the x86-64 System V and AArch64 rules for a 16-byte struct), and a returned
``cpVect`` as an LLVM ``{double, double}`` (which LLVM lowers to the platform's rule itself).
Other conventions (Windows) pass these structs by reference: :func:`usable` says no there, and
``PymunkSimulator`` compares the kernels with its direct path once per process before it uses
them (``pymunk_backend.compiled_agrees``).
"""

from __future__ import annotations

import math
import os
import platform
import sys

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from acquire_pymunk import dynamics
from acquire_pymunk._compiled import kernel

__all__ = ["N_POINTERS", "bind", "chipmunk_rays", "chipmunk_step", "rays", "step", "usable"]

_LL = {"p": ir.IntType(64), "d": ir.DoubleType(), "a": ir.IntType(64)}
_RETURNS = {
    "v": (ir.VoidType(), types.void),
    "d": (ir.DoubleType(), types.float64),
    "p": (ir.IntType(64), types.int64),
    "dd": (ir.LiteralStructType([ir.DoubleType()] * 2), types.UniTuple(types.float64, 2)),
}


def _c_function(ret: str, kinds: str):
    """An intrinsic ``call(address, *args)`` calling the C function at ``address``; ``kinds``
    spells the arguments (``p`` a pointer or 64-bit integer, ``d`` a double, ``a`` an array,
    passed as its data pointer) and ``ret`` the result (``v``, ``d``, ``p``, ``dd``)."""
    ret_ll, ret_nb = _RETURNS[ret]

    def typer(typingctx, address, *args):
        argtys = []
        for k, a in zip(kinds, args, strict=True):
            if k == "a" and not isinstance(a, types.Array):
                return None
            argtys.append(a if k == "a" else types.float64 if k == "d" else types.int64)

        def codegen(context, builder, signature, llargs):
            values = []
            for k, ty, given, v in zip(kinds, signature.args[1:], args, llargs[1:], strict=True):
                if k == "a":
                    data = context.make_array(ty)(context, builder, v).data
                    values.append(builder.ptrtoint(data, _LL["a"]))
                else:
                    values.append(context.cast(builder, v, given, ty))
            fnty = ir.FunctionType(ret_ll, [_LL[k] for k in kinds])
            address = context.cast(builder, llargs[0], signature.args[0], types.int64)
            result = builder.call(builder.inttoptr(address, fnty.as_pointer()), values)
            if ret == "v":
                return context.get_dummy_value()
            if ret == "dd":
                parts = [builder.extract_value(result, 0), builder.extract_value(result, 1)]
                return context.make_tuple(builder, signature.return_type, parts)
            return result

        return ret_nb(types.int64, *argtys), codegen

    names = ", ".join(f"a{i}" for i in range(len(kinds)))
    namespace = {"typer": typer}
    # numba reads an intrinsic's parameters from its signature: spell them out
    exec(f"def call(typingctx, address, {names}):\n    return typer(typingctx, address, {names})",
         namespace)  # fmt: skip
    return intrinsic(namespace["call"])


_void_pd = _c_function("v", "pd")  # cpSpaceStep, cpBodySetAngularVelocity, cpBodySetAngle
_void_pdd = _c_function("v", "pdd")  # cpBodySetVelocity, cpBodySetPosition (a cpVect)
_double_p = _c_function("d", "p")  # cpBodyGetAngle
_vect_p = _c_function("dd", "p")  # cpBodyGetPosition
_point_query = _c_function("p", "pdddppa")  # cpSpacePointQueryNearest
_segment_query = _c_function("p", "pdddddppa")  # cpSpaceSegmentQueryFirst

# The pointer array (``bind``): the space, the robot's body, the walls-only filter, then the functions
P_SPACE, P_BODY, P_GROUP, P_CATEGORIES_MASK = range(4)
P_STEP, P_SET_VELOCITY, P_SET_ANGULAR, P_GET_POSITION, P_GET_ANGLE = range(4, 9)
P_SET_ANGLE, P_SET_POSITION, P_POINT_QUERY, P_SEGMENT_QUERY = range(9, 13)
N_POINTERS = 13
_FUNCTIONS = (
    "cpSpaceStep", "cpBodySetVelocity", "cpBodySetAngularVelocity", "cpBodyGetPosition",
    "cpBodyGetAngle", "cpBodySetAngle", "cpBodySetPosition", "cpSpacePointQueryNearest",
    "cpSpaceSegmentQueryFirst",
)  # fmt: skip
INFO_ALPHA = 5
"""``cpSegmentQueryInfo``'s ``alpha`` as a float64 index (after the shape, the point, the normal)."""

_wrap = kernel(dynamics.wrap_heading)
_speeds = kernel(dynamics.capped_speeds)
_settle = kernel(dynamics.settle)


@kernel(inline="always")
def chipmunk_step(s, ptr, info, a, alpha, keep, max_speed, cap, radius):
    """The simulator's direct step on ``s = [x, y, θ, v, θ̇]`` in place; True on collision."""
    body, space = ptr[P_BODY], ptr[P_SPACE]
    x, y, theta, v, omega = s[0], s[1], s[2], s[3], s[4]
    # the pre-step: velocities for Chipmunk's integrator
    _void_pdd(ptr[P_SET_VELOCITY], body, v * math.cos(theta), v * math.sin(theta))
    _void_pd(ptr[P_SET_ANGULAR], body, omega)
    _void_pd(ptr[P_STEP], space, 1.0)
    nx, ny = _vect_p(ptr[P_GET_POSITION], body)
    theta = _wrap(_double_p(ptr[P_GET_ANGLE], body))
    _void_pd(ptr[P_SET_ANGLE], body, theta)
    s[2] = theta
    hit = _point_query(ptr[P_POINT_QUERY], space, nx, ny, radius, ptr[P_GROUP],
                       ptr[P_CATEGORIES_MASK], info[0])  # fmt: skip
    if hit != 0:  # the revert rule, on Chipmunk's side; the state's is settle's
        _void_pdd(ptr[P_SET_POSITION], body, x, y)
    nv, nw = _speeds(v, omega, a, alpha, keep, max_speed, cap)
    s[0], s[1], s[3], s[4] = _settle(x, y, nx, ny, nv, nw, hit != 0)
    return hit != 0


@kernel(inline="always")
def chipmunk_rays(s, ptr, info, angles, max_range, out):
    """The sonars by ``cpSpaceSegmentQueryFirst`` from ``(s[0], s[1])`` along ``angles``."""
    x, y = s[0], s[1]
    for i in range(angles.shape[0]):
        ex = x + max_range * math.cos(angles[i])
        ey = y + max_range * math.sin(angles[i])
        # a miss leaves alpha at 1: the reading is then max_range, as in Pymunk's wrapper
        _segment_query(ptr[P_SEGMENT_QUERY], ptr[P_SPACE], x, y, ex, ey, 0.0, ptr[P_GROUP],
                       ptr[P_CATEGORIES_MASK], info[1])  # fmt: skip
        out[i] = info[1, INFO_ALPHA] * max_range


def usable() -> bool:
    """Whether the kernels' calling convention is the platform's (64-bit Linux or macOS on
    x86-64 or ARM64) and compiled code runs at all (not under ``NUMBA_DISABLE_JIT``)."""
    if os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"):
        return False
    machine = platform.machine().lower()
    return sys.platform in ("linux", "darwin") and machine in ("x86_64", "amd64", "arm64",
                                                              "aarch64")  # fmt: skip


def bind(space, body, walls_only) -> np.ndarray:
    """The pointer array of a Pymunk space, its robot body and the walls-only query filter."""
    from pymunk._chipmunk_cffi import ffi, lib

    def address(obj) -> int:
        return int(ffi.cast("uintptr_t", obj))

    ptr = np.zeros(N_POINTERS, dtype=np.int64)
    ptr[P_SPACE], ptr[P_BODY] = address(space._space), address(body._body)
    words = [walls_only.group, walls_only.categories | (walls_only.mask << 32)]
    ptr[P_GROUP : P_CATEGORIES_MASK + 1] = np.array(words, dtype=np.uint64).view(np.int64)
    for i, name in enumerate(_FUNCTIONS):
        ptr[P_STEP + i] = address(ffi.addressof(lib, name))
    return ptr


@kernel
def step(s, ptr, info, a, alpha, keep, max_speed, cap, radius):
    """:func:`chipmunk_step`, called from Python (the simulator's own step)."""
    return chipmunk_step(s, ptr, info, a, alpha, keep, max_speed, cap, radius)


@kernel
def rays(s, ptr, info, angles, max_range, out):
    """:func:`chipmunk_rays`, called from Python (the simulator's own ray casts)."""
    chipmunk_rays(s, ptr, info, angles, max_range, out)
    return out
