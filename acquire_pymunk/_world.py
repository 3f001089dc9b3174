"""The foraging world's step in compiled code: the physics of either backend, food and reward, sensors.

:class:`~acquire_pymunk.task.ForagingTask` keeps its whole state in a :class:`World` record, and
these kernels are the task's rules (the only copy): :func:`after_move` (the room, eating, the
food's respawn), :func:`sense` (every observation entry but the sonars) and, around them,
:func:`env_step`, which moves the robot first (the analytic backend's kernel, or Chipmunk called
from compiled code) and casts the sonars after. A simulator that cannot run compiled (the NumPy
reference, Pymunk's wrapper path) moves and casts in Python, between the same two rules.

The arithmetic is the Python task's, operation for operation: :func:`hypot` is CPython 3.12's
``math.hypot`` (lossless squaring, one correction; numba's would call the C library's; Python
3.11's ``math.hypot`` follows an older rule that can differ in the last bit, so the task's
distances are the same on every interpreter, and 3.12's on 3.11 too) and
:func:`remainder` is ``math.remainder``, so that results stay bit-identical (a test compares them).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from acquire_pymunk._compiled import flat_entry, kernel
from acquire_pymunk._rooms import room_at
from acquire_pymunk.backends._chipmunk import chipmunk_rays, chipmunk_step
from acquire_pymunk.backends._kernels import analytic_step, cast_rays
from acquire_pymunk.learning.kernels.draws import integers, random

__all__ = [
    "BACKEND_ANALYTIC",
    "BACKEND_CHIPMUNK",
    "BACKEND_PYTHON",
    "N_FOOD_SLICES",
    "N_SIDES",
    "World",
    "after_move_flat",
    "env_step_flat",
    "hypot",
    "remainder",
    "sense_flat",
    "wrap_bearing",
]

TWO_PI = 2.0 * math.pi
N_FOOD_SLICES = 8
SLICE_WIDTH = TWO_PI / N_FOOD_SLICES

BACKEND_ANALYTIC, BACKEND_CHIPMUNK, BACKEND_PYTHON = range(3)
"""Who moves the robot and casts the sonars: the analytic kernels, Chipmunk from compiled code, or
the simulator's Python methods (the compiled step then is not used)."""
RESPAWN_CENTRE, RESPAWN_UNIFORM = range(2)
# World.ints
W_BACKEND, W_ROOM, W_FOOD_ROOM, W_LIT, W_COLLIDED, W_ATE, W_RESPAWN = range(7)
W_I_DOOR, W_I_FOOD, W_I_SLICE, W_I_PLACE, W_I_MOTION, W_I_SIDES, W_I_COMPASS = range(7, 14)
W_N_SONAR = 14
W_CAME_FROM, W_I_MEMORY = 15, 16
W_STEP, W_PHASE, W_PHASE_END, W_SHIFTED = range(17, 21)
N_WORLD_INT = 21
# World.floats
V_KEEP, V_MAX_SPEED, V_CAP, V_RADIUS, V_SONAR_RANGE, V_FOOD_RANGE = range(6)
V_EAT2, V_MARGIN, V_FOOD_X, V_FOOD_Y, V_DIAGONAL = range(6, 11)
N_WORLD_FLOAT = 11
N_SIDES = 4
"""East, north, west, south (``scenario.DOOR_SIDES``)."""


class World(NamedTuple):
    """The task's state and its world's constants, as the compiled step reads them."""

    ints: np.ndarray
    """``W_*``: the backend, the robot's room, the food's room, the lit food slice (or -1),
    whether the last step collided and ate, the respawn rule, the sensor blocks' offsets (-1 for
    a block the robot does not have), the number of sonars, the room the robot was in before
    its own and the memory block's offset; the steps since the reset, the food's phase, the
    step it ends at, and whether the food moved to a new phase's rooms this step."""
    floats: np.ndarray
    """``V_*``: 1 − μ, the speed caps, the robot's radius, the sonar and food ranges, the eat
    radius squared, the respawn margin, the food's position, the world's diagonal."""
    state: np.ndarray
    """The simulator's ``[x, y, θ, v, θ̇]``."""
    actions: np.ndarray
    """``(actions, 2)``: ``(a, θ̈)`` per primitive."""
    walls: np.ndarray
    """``(9, walls)``: the analytic wall arrays (``geometry.WallSet``), point query then rays."""
    pointers: np.ndarray
    """Chipmunk's addresses (``_chipmunk.bind``; zeros off the Pymunk backend)."""
    info: np.ndarray
    """``(2, 6)``: Chipmunk's query out-structs."""
    sonar: np.ndarray
    """``(2, rays)``: the sonars' bearings, and their world-frame angles this step; then the
    compass's four world-frame angles in both rows (``W_N_SONAR`` sonars first)."""
    rooms: np.ndarray
    """``(rooms, 7)``: ``Scenario.room_boxes``, and 1.0 for a room food may reappear in."""
    phases: np.ndarray
    """``int64 (phases, 1 + rooms)``: the food's schedule (``FoodSpec.phases``), each phase's
    steps and 1 for each room food appears in during it (which replace ``rooms``' column 6);
    no rows for food that does not move."""
    doors: np.ndarray
    """``(doors of every room, 3)``: each room's door centres and the side of the room each is in
    (``N_SIDES``), room after room ..."""
    room_doors: np.ndarray
    """... room ``r``'s in rows ``room_doors[r]:room_doors[r + 1]``."""
    obs: np.ndarray
    """The observation."""
    raw: np.ndarray
    rs: np.ndarray
    """The food's random stream (``rng.RandomStream`` over the environment's generator)."""


@kernel(inline="always")
def _two_product(x, y):
    """``x·y`` and its rounding error, exactly (Dekker's product: no fused multiply-add)."""
    z = x * y
    c = 134217729.0  # 2**27 + 1
    t = c * x
    xh = t - (t - x)
    xl = x - xh
    t = c * y
    yh = t - (t - y)
    yl = y - yh
    return z, xh * yh - z + xh * yl + xl * yh + xl * yl


@kernel
def hypot(x, y):
    """``math.hypot(x, y)`` of CPython 3.12 and later, bit for bit: the scaled, losslessly
    squared sum with one differential correction (3.11's can differ in the last bit)."""
    ax, ay = abs(x), abs(y)
    big = max(ax, ay)
    if math.isinf(ax) or math.isinf(ay):
        return math.inf
    if math.isnan(ax) or math.isnan(ay):
        return math.nan
    if big == 0.0:
        return big
    _, e = math.frexp(big)
    if e < -1023:  # subnormal: scale up first, as CPython does
        tiny = 2.2250738585072014e-308
        return tiny * hypot(ax / tiny, ay / tiny)
    scale = math.ldexp(1.0, -e)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (ax, ay):
        hi, lo = _two_product(v * scale, v * scale)
        s = csum + hi
        frac2 += (csum - s) + hi
        csum = s
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _two_product(-h, h)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    h += (csum - 1.0 + (frac1 + frac2)) / (2.0 * h)
    return h / scale


@kernel
def remainder(x, y):
    """``math.remainder(x, y)`` for finite ``x`` and ``y != 0``: IEEE 754's, exact."""
    ax, ay = abs(x), abs(y)
    m = np.fmod(ax, ay)
    c = ay - m
    if m < c:
        r = m
    elif m > c:
        r = -c
    else:  # halfway: the even multiple
        r = m - 2.0 * np.fmod(0.5 * (ax - m), ay)
    return math.copysign(1.0, x) * r


@kernel
def wrap_bearing(angle):
    """Wrap an angle to (−π, π].

    >>> wrap_bearing(math.pi), wrap_bearing(-math.pi), round(wrap_bearing(3 * math.pi / 2), 12)
    (3.141592653589793, 3.141592653589793, -1.570796326795)
    """
    angle = remainder(angle, TWO_PI)  # in [−π, π], exact
    return math.pi if angle <= -math.pi else angle


@kernel(inline="always")
def _food_room(world, r):
    """Whether food may appear in room ``r`` now (its phase's rooms, if it moves)."""
    if world.phases.shape[0] == 0:
        return world.rooms[r, 6] != 0.0
    return world.phases[world.ints[W_PHASE], 1 + r] != 0


@kernel(inline="always")
def _respawn(world):
    """The food reappears in a food room the robot is not in, drawn uniformly among them: at its
    centre, or at a uniform point ``margin`` from its walls. (With food in every room this is
    the ``k``-th room but the robot's: the draws of every earlier world.)"""
    wi, wf, rooms = world.ints, world.floats, world.rooms
    room = wi[W_ROOM]
    n = 0
    for r in range(rooms.shape[0]):
        if r != room and _food_room(world, r):
            n += 1
    k = integers(world.raw, world.rs, n)
    target = -1
    for r in range(rooms.shape[0]):
        if r != room and _food_room(world, r):
            if k == 0:
                target = r
                break
            k -= 1
    if wi[W_RESPAWN] == RESPAWN_CENTRE:
        fx, fy = rooms[target, 4], rooms[target, 5]
    else:  # Generator.uniform(low, high): low + (high - low) * random()
        m = wf[V_MARGIN]
        low, high = rooms[target, 0] + m, rooms[target, 2] - m
        fx = low + (high - low) * random(world.raw, world.rs)
        low, high = rooms[target, 1] + m, rooms[target, 3] - m
        fy = low + (high - low) * random(world.raw, world.rs)
    wf[V_FOOD_X], wf[V_FOOD_Y] = fx, fy
    wi[W_FOOD_ROOM] = target


@kernel(inline="always")
def after_move(world, collided):
    """After the robot moved (or reverted): its room, whether it ate, the food's respawn; the
    reward."""
    wi, wf, s, rooms = world.ints, world.floats, world.state, world.rooms
    wi[W_COLLIDED] = collided
    x, y = s[0], s[1]
    if not collided:  # a reverted step stays in its room
        b = rooms[wi[W_ROOM]]
        if not (b[0] <= x <= b[2] and b[1] <= y <= b[3]):
            room = room_at(rooms, x, y, wi[W_ROOM])
            if room < 0:
                raise RuntimeError("the robot's centre left the world")
            wi[W_CAME_FROM] = wi[W_ROOM]
            wi[W_ROOM] = room
    dx, dy = wf[V_FOOD_X] - x, wf[V_FOOD_Y] - y
    ate = dx * dx + dy * dy <= wf[V_EAT2]
    wi[W_ATE] = ate
    if ate:
        _respawn(world)
    wi[W_STEP] += 1
    if world.phases.shape[0] != 0:
        _schedule(world)
    return 1.0 if ate else 0.0


@kernel(inline="always")
def _schedule(world):
    """At the end of a phase, the next one (cycling), and the food moves to one of its rooms."""
    wi, phases = world.ints, world.phases
    wi[W_SHIFTED] = wi[W_STEP] == wi[W_PHASE_END]
    if wi[W_SHIFTED]:
        p = (wi[W_PHASE] + 1) % phases.shape[0]
        wi[W_PHASE] = p
        wi[W_PHASE_END] += phases[p, 0]
        _respawn(world)


@kernel(inline="always")
def sense(world):
    """Every observation entry but the sonars (the table in ``task``'s docstring)."""
    wi, wf, obs = world.ints, world.floats, world.obs
    s = world.state
    x, y, theta, v, omega = s[0], s[1], s[2], s[3], s[4]
    room = wi[W_ROOM]
    best, bx, by = _nearest_door(world, room, -1, x, y)  # the nearest doorway of the room
    i = wi[W_I_DOOR]
    obs[i] = best
    obs[i + 1] = wrap_bearing(math.atan2(by - y, bx - x) - theta) if best > 0.0 else 0.0
    fx, fy, food_range = wf[V_FOOD_X], wf[V_FOOD_Y], wf[V_FOOD_RANGE]
    dist = hypot(fx - x, fy - y)
    i, j = wi[W_I_FOOD], wi[W_I_SLICE]
    if wi[W_LIT] >= 0:
        obs[wi[W_LIT]] = 0.0
        wi[W_LIT] = -1
    if dist <= food_range:
        bearing = wrap_bearing(math.atan2(fy - y, fx - x) - theta) if dist > 0.0 else 0.0
        obs[i], obs[i + 1], obs[i + 2] = 1.0, dist, bearing
        k = min(int((bearing % TWO_PI) // SLICE_WIDTH), N_FOOD_SLICES - 1)
        wi[W_LIT] = j + k
        obs[j + k] = 1.0 - dist / food_range
    else:
        obs[i], obs[i + 1], obs[i + 2] = 0.0, food_range, 0.0
    i = wi[W_I_PLACE]
    obs[i] = room
    obs[i + 1] = 1.0 if wi[W_FOOD_ROOM] != room else 0.0
    i = wi[W_I_MOTION]
    obs[i], obs[i + 1] = v, omega
    if wi[W_I_SIDES] >= 0:
        _sense_sides(world, wi[W_I_SIDES], x, y, theta)
    if wi[W_I_COMPASS] >= 0:
        obs[wi[W_I_COMPASS] + N_SIDES] = theta  # the ranges are ray casts (``_cast``)
    if wi[W_I_MEMORY] >= 0:
        obs[wi[W_I_MEMORY]] = wi[W_CAME_FROM]


@kernel(inline="always")
def _nearest_door(world, room, side, x, y):
    """The nearest doorway of ``room`` on ``side`` (-1: on any): its distance (inf for none) and
    centre."""
    best, bx, by = math.inf, 0.0, 0.0
    for j in range(world.room_doors[room], world.room_doors[room + 1]):
        if side >= 0 and world.doors[j, 2] != side:
            continue
        cx, cy = world.doors[j, 0], world.doors[j, 1]
        d = hypot(cx - x, cy - y)
        if d < best:
            best, bx, by = d, cx, cy
    return best, bx, by


@kernel(inline="always")
def _sense_sides(world, i, x, y, theta):
    """Per side of the robot's room, the nearest doorway on it: distance and bearing (the
    world's diagonal and 0 for a side without one)."""
    obs, room = world.obs, world.ints[W_ROOM]
    for k in range(N_SIDES):
        best, bx, by = _nearest_door(world, room, k, x, y)
        if best == math.inf:
            obs[i + 2 * k], obs[i + 2 * k + 1] = world.floats[V_DIAGONAL], 0.0
        else:
            obs[i + 2 * k] = best
            obs[i + 2 * k + 1] = (
                wrap_bearing(math.atan2(by - y, bx - x) - theta) if best > 0.0 else 0.0
            )


@kernel(inline="always")
def _move(world, action):
    """The physics step of a compiled backend; whether it collided."""
    a, alpha = world.actions[action, 0], world.actions[action, 1]
    f = world.floats
    if world.ints[W_BACKEND] == BACKEND_CHIPMUNK:
        return chipmunk_step(world.state, world.pointers, world.info, a, alpha, f[V_KEEP],
                             f[V_MAX_SPEED], f[V_CAP], f[V_RADIUS])  # fmt: skip
    w = world.walls
    return analytic_step(world.state, a, alpha, f[V_KEEP], f[V_MAX_SPEED], f[V_CAP],
                         f[V_RADIUS], w[0], w[1], w[2], w[3], w[4])  # fmt: skip


@kernel(inline="always")
def _cast(world):
    """The sonars of a compiled backend into the observation's first entries, and the
    compass's ranges (if the robot has one) into its block."""
    sonar, s, n = world.sonar, world.state, world.ints[W_N_SONAR]
    for k in range(n):
        sonar[1, k] = sonar[0, k] + s[2]
    _rays(world, sonar[1, :n], world.obs[:n])
    i = world.ints[W_I_COMPASS]
    if i >= 0:
        _rays(world, sonar[1, n:], world.obs[i : i + N_SIDES])


@kernel(inline="always")
def _rays(world, angles, out):
    """Ray casts from the robot along world-frame ``angles`` into ``out``."""
    s = world.state
    if world.ints[W_BACKEND] == BACKEND_CHIPMUNK:
        chipmunk_rays(s, world.pointers, world.info, angles, world.floats[V_SONAR_RANGE], out)
    else:
        w = world.walls
        cast_rays(s[0], s[1], angles, world.floats[V_SONAR_RANGE], w[5], w[6], w[7], w[8], out)


@kernel(inline="always")
def env_step(action, world):
    """One step of the task on a compiled backend: move, the room, eat, the sonars and the
    other sensors; the reward (the observation is left in ``world.obs``)."""
    reward = after_move(world, _move(world, action))
    _cast(world)
    sense(world)
    return reward


@kernel
def _after_move_entry(collided, world):
    return after_move(world, collided)


@kernel
def _sense_entry(world):
    sense(world)


env_step_flat = flat_entry(__file__, __name__, "env_step_flat", "action", env_step, World)
"""``env_step(action, World(...))`` with the record's arrays one by one (numba unboxes arrays
fast, tuples slowly)."""
after_move_flat = flat_entry(__file__, __name__, "after_move_flat", "collided", _after_move_entry,
                             World)  # fmt: skip
sense_flat = flat_entry(__file__, __name__, "sense_flat", "", _sense_entry, World)
