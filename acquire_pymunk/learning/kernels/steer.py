"""The scripted forager's controller in compiled code: steer to a target at a given bearing."""

from __future__ import annotations

import math

import numpy as np

from acquire_pymunk._compiled import kernel

__all__ = ["scripted_act", "steer", "tour_bearing"]

FRICTION_KEEP = 0.9
"""1 − μ: the controller's one-step forecast of the speeds (the paper's friction)."""
ANGULAR = np.array([0.0, -0.15, -0.10, -0.05, 0.05, 0.10, 0.15])
ANGULAR_ACTIONS = np.array([0, 7, 8, 9, 10, 11, 12])
"""The angular accelerations and their actions (the paper's action order), "none" first."""


@kernel
def steer(bearing, omega, v, ahead, turn_gain, cruise_speed, drive_when_idle):
    """A proportional controller that steers to a target at egocentric ``bearing``
    (radians, positive to the left), given the turn rate ``omega`` and speed ``v``: it turns
    until the target is ahead, then accelerates to ``cruise_speed``, less when the target
    is off to the side, at most 0.1 ft/step when the wall ``ahead`` is nearer than 1.2 ft
    (``ahead`` < 0: no sonar ahead). Returns the primitive action (the paper's order).

    Where no angular acceleration brings θ̇ within 0.02 of the one wanted, it turns; if the best
    is none at all (a target 0.04–0.05 rad off, at rest), it would wait for ever: with
    ``drive_when_idle`` it drives instead (the tour's controller; the nearest-doorway forager
    keeps the rule it was published with)."""
    if abs(bearing) > 2.5 and omega != 0.0:  # behind: keep turning the way we already turn
        bearing = math.copysign(abs(bearing), omega)
    want_omega = min(max(turn_gain * bearing, -0.35), 0.35)
    # the angular acceleration whose next θ̇ comes closest to the one wanted
    k = 0
    best = abs(FRICTION_KEEP * omega + ANGULAR[0] - want_omega)
    for j in range(1, ANGULAR.shape[0]):
        err = abs(FRICTION_KEEP * omega + ANGULAR[j] - want_omega)
        if err < best:
            k, best = j, err
    # math.pow, not **: the same correctly rounded pow as CPython's float ** 4
    want_v = cruise_speed * math.pow(max(0.0, math.cos(bearing)), 4.0)
    if 0.0 <= ahead < 1.2:
        want_v = min(want_v, 0.1)
    if abs(bearing) > 0.6 or (best > 0.02 and not (drive_when_idle and k == 0)):
        return ANGULAR_ACTIONS[k]
    dv = want_v - FRICTION_KEEP * v
    if dv > 0.025:
        return 4 if dv < 0.075 else (5 if dv < 0.125 else 6)
    if dv < -0.025:
        return 3 if dv > -0.075 else (2 if dv > -0.125 else 1)
    return 0


# ScriptedForager's observation entries (``idx``), in this order
(S_FOOD_VISIBLE, S_FOOD_BEARING, S_DOOR_BEARING, S_SPEED, S_ANGULAR, S_EATEN_IN_ROOM, S_AHEAD,
 S_ROOM, S_SIDES, S_LEFT, S_RIGHT) = range(11)  # fmt: skip
N_SCRIPTED = 11
# ScriptedForager's memory (``pos``): where it is on its tour; the steps of an escape left, and
# the way it turns
P_TOUR, P_ESCAPE, P_TURN = range(3)
ESCAPE_TURN, ESCAPE_DRIVE = 6, 6
"""Steps of an escape from a wall it ran into: turning away, then driving straight."""


@kernel
def tour_bearing(obs, idx, tour, pos):
    """The bearing of the doorway by which the room ``tour`` leaves the robot's room, or NaN for
    no tour (``tour`` empty, or no side sensors: ``idx[S_SIDES]`` < 0) or a room not on it.

    ``tour`` is ``(2, L)``: a closed walk of rooms, and the side (``_world.N_SIDES``) by which the
    walk leaves each; ``pos[P_TOUR]``, where the robot is on it. A robot found in another room than
    ``tour[0, pos[P_TOUR]]`` (it went through a door) moves on to that room's next place on the walk."""
    n = tour.shape[1]
    if n == 0 or idx[S_SIDES] < 0:
        return math.nan
    room, p = int(obs[idx[S_ROOM]]), pos[P_TOUR]
    q = 0
    while q < n and tour[0, (p + q) % n] != room:
        q += 1
    if q == n:
        return math.nan
    pos[P_TOUR] = p = (p + q) % n
    return obs[idx[S_SIDES] + 2 * tour[1, p] + 1]


@kernel
def scripted_act(obs, idx, params, bounds, tour, pos):
    """The scripted forager's action: steer to the food when it is in the robot's room, else to
    the doorway its tour of the rooms leaves by (``tour_bearing``), or with no tour to the
    nearest doorway. ``idx`` holds the entries it reads (``S_*``; ``S_AHEAD`` < 0: no sonar
    ahead), ``params`` the turn gain and the cruise speed, ``bounds`` ``(2, entries)`` the range
    it accepts; -2 for an observation outside them (or of another length), read no further."""
    if obs.shape[0] != bounds.shape[1]:
        return -2
    for k in range(obs.shape[0]):
        if not (bounds[0, k] <= obs[k] <= bounds[1, k]):
            return -2
    v, omega = obs[idx[S_SPEED]], obs[idx[S_ANGULAR]]
    if obs[idx[S_FOOD_VISIBLE]] > 0.5 and obs[idx[S_EATEN_IN_ROOM]] < 0.5:
        bearing = obs[idx[S_FOOD_BEARING]]
    else:  # the food is in another room (maybe visible through the wall): a doorway first
        bearing = tour_bearing(obs, idx, tour, pos)
        if math.isnan(bearing):  # no tour: the nearest doorway (the paper's world needs no more)
            bearing = obs[idx[S_DOOR_BEARING]]
        else:
            bearing = _escape(obs, idx, pos, bearing, v, omega)
    ahead = obs[idx[S_AHEAD]] if idx[S_AHEAD] >= 0 else -1.0
    touring = tour.shape[1] > 0 and idx[S_SIDES] >= 0
    return steer(bearing, omega, v, ahead, params[0], params[1], touring)


@kernel(inline="always")
def _escape(obs, idx, pos, bearing, v, omega):
    """The bearing to steer by, out of a deadlock: on the tour, a straight line to a doorway may
    graze its jamb, and a step that collides ends at rest where it started, so the robot would
    push into the jamb forever. Stopped dead (``v = θ̇ = 0``: only a collision or the start
    leaves it so), it turns away from the nearer of its forward sonars, then drives straight
    (``ESCAPE_TURN``, ``ESCAPE_DRIVE`` steps), then steers to its target again."""
    if v == 0.0 and omega == 0.0 and pos[P_ESCAPE] == 0:
        left = obs[idx[S_LEFT]] if idx[S_LEFT] >= 0 else math.inf
        right = obs[idx[S_RIGHT]] if idx[S_RIGHT] >= 0 else math.inf
        pos[P_ESCAPE] = ESCAPE_TURN + ESCAPE_DRIVE
        pos[P_TURN] = -1 if left < right else 1
    if pos[P_ESCAPE] == 0:
        return bearing
    pos[P_ESCAPE] -= 1
    return 1.5 * pos[P_TURN] if pos[P_ESCAPE] >= ESCAPE_DRIVE else 0.0
