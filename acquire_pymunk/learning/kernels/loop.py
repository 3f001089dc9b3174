"""A run's steps in one compiled loop: the world's step (``_world.env_step``), the agent's step
(``step.agent_step`` or ``steer.scripted_act``), acQuire's reward history and trajectory
(``history``), and what the run records (rewards, the running macro, positions, the subgoal map).

The loop returns to Python (``learning.run``) at the end of the chunk it was given, and before any
step it cannot take itself: when a random stream needs refilling (``EXIT_REFILL``: nothing was
done), and when the agent's step needs Python (``EXIT_AGENT``: the world has stepped, the reward is
returned, and Python's ``agent.step`` takes it from there): a reward peak (discovery) or a pruning
step of acQuire, a full cluster table, trajectory or subgoal map, or an observation the agent
refuses. Every rule it applies is a kernel the Python path calls too.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from acquire_pymunk._compiled import flat_entry, kernel
from acquire_pymunk._world import World, env_step
from acquire_pymunk.learning.kernels import records
from acquire_pymunk.learning.kernels.history import (
    append_cluster,
    map_add,
    map_tile,
    push_reward,
    would_peak,
)
from acquire_pymunk.learning.kernels.records import (
    I_CLUSTER,
    I_NCLUSTERS,
    I_NCOL,
    I_RUNNING,
    I_T,
    MODE_ACT,
    MODE_CLUSTER,
    MODE_FROZEN,
)
from acquire_pymunk.learning.kernels.steer import scripted_act
from acquire_pymunk.learning.kernels.step import agent_step

__all__ = ["Acquire", "Recorder", "run_macro_q_flat", "run_scripted_flat"]

EXIT_DONE, EXIT_REFILL, EXIT_AGENT = range(3)
MARGIN = 256
"""Raw outputs a stream must hold before a step (``rng.MARGIN``)."""
MAP_NONE, MAP_CLUSTERS, MAP_MACROS = range(3)
"""What the subgoal map counts: nothing, the current cluster's visits, every reached macro's."""
R_MAP, R_POSITIONS, R_TASK_DRAWS = range(3)


class Recorder(NamedTuple):
    """What a run records per step, and the subgoal map."""

    rewards: np.ndarray
    """``uint8 (steps,)``."""
    running: np.ndarray
    """``int16 (steps,)``: the macro running before each step, or -1."""
    positions: np.ndarray
    """``(steps, 2)`` true positions, or ``(0, 2)``."""
    counts: np.ndarray
    """``int32 (rows, ny, nx)``: the subgoal map's histograms (``SubgoalMap``)."""
    grid: np.ndarray
    """The map's grid ``[x0, y0, tile, nx, ny]``."""
    flags: np.ndarray
    """``R_*``: what the map counts (``MAP_*``), whether positions are kept, whether the
    world's respawns draw random numbers."""


class Acquire(NamedTuple):
    """acQuire's per-step bookkeeping (placeholders for the other learners)."""

    history: np.ndarray
    """The peak detector's ``[before, candidate, threshold]``."""
    trajectory: np.ndarray
    length: np.ndarray
    """The current trajectory's buffer and ``[length]``."""
    limits: np.ndarray
    """``[whether the agent is acQuire, steps between prunings (0: never), cluster capacity,
    whether it learns nothing (evaluation)]``."""


@kernel(inline="always")
def _refill_needed(world, rec, stream):
    if stream.pos[1] - stream.pos[0] < MARGIN:
        return True
    return rec.flags[R_TASK_DRAWS] != 0 and world.rs[1] - world.rs[0] < MARGIN


@kernel(inline="always")
def _world_step(t, action, world, rec, running):
    """The world's step ``t``, recorded: its reward."""
    rec.running[t] = running
    reward = env_step(action, world)
    if reward != 0.0:
        rec.rewards[t] = reward
    return reward


@kernel(inline="always")
def _needs_python(reward, acq, rec, si):
    """Whether acQuire's step must run in Python: discovery or pruning after it, or a table
    that has to grow first."""
    if would_peak(acq.history, reward):
        return True
    every = acq.limits[1]
    if every > 0 and (si[I_T] + 1) % every == 0:
        return True
    n = si[I_NCLUSTERS]
    if n >= acq.limits[2] or acq.length[0] >= acq.trajectory.shape[0]:
        return True
    return rec.flags[R_MAP] == MAP_CLUSTERS and n >= rec.counts.shape[0]


@kernel(inline="always")
def _record_position(t, world, rec):
    """The robot's true position after step ``t``, if the run keeps them."""
    if rec.flags[R_POSITIONS]:
        rec.positions[t, 0] = world.state[0]
        rec.positions[t, 1] = world.state[1]


@kernel(inline="always")
def _record_map(world, rec, si, status, n_p):
    """The subgoal map after the agent's step: the current cluster's visit, or every reached
    macro's."""
    kind = rec.flags[R_MAP]
    x, y = world.state[0], world.state[1]
    if kind == MAP_CLUSTERS:
        if si[I_CLUSTER] >= 0:
            map_add(rec.counts, si[I_CLUSTER], rec.grid, x, y)
    elif kind == MAP_MACROS:
        iy, ix = map_tile(rec.grid, x, y)
        for m in range(si[I_NCOL] - n_p):
            if status[1, m]:
                rec.counts[m, iy, ix] += 1


@kernel
def run_macro_q(t, end, action, world, rec, acq, settings, state, stream, values, coding,
                macro_coding, work, subgoals, stats, clusters):  # fmt: skip
    """Steps ``t`` to ``end`` of a Macro Q-learner (acQuire with ``acq.limits[0]``); returns
    ``(next step, next action, EXIT_*, the reward of a step left to Python)``."""
    si = state.ints
    acquire = acq.limits[0] != 0
    frozen = acq.limits[3] != 0
    mode = MODE_ACT | (MODE_CLUSTER if acquire else 0) | (MODE_FROZEN if frozen else 0)
    discovers = acquire and not frozen
    n_p = settings.ints[records.C_NP]
    while t < end:
        if _refill_needed(world, rec, stream):
            return t, action, EXIT_REFILL, 0.0
        reward = _world_step(t, action, world, rec, si[I_RUNNING])
        if discovers and _needs_python(reward, acq, rec, si):
            return t, action, EXIT_AGENT, reward
        previous = si[I_CLUSTER]
        nxt = agent_step(world.obs, reward, mode, settings, state, stream, values, coding,
                         macro_coding, work, subgoals, stats, clusters)  # fmt: skip
        if nxt < 0:  # refused (nothing changed): Python's step says why
            return t, action, EXIT_AGENT, reward
        action = nxt
        if discovers:  # save (s_t, a_t, r_t): the cluster of s_t joins the trajectory
            append_cluster(acq.trajectory, acq.length, previous)
            push_reward(acq.history, reward)
        _record_position(t, world, rec)
        _record_map(world, rec, si, work.status, n_p)
        t += 1
    return t, action, EXIT_DONE, 0.0


@kernel
def run_scripted(t, end, action, world, rec, entries, params, bounds, tour, pos):
    """Steps ``t`` to ``end`` of the scripted forager (``steer.scripted_act``; it has no macros
    and no clusters, so no subgoal map)."""
    while t < end:
        if rec.flags[R_TASK_DRAWS] != 0 and world.rs[1] - world.rs[0] < MARGIN:
            return t, action, EXIT_REFILL, 0.0
        reward = _world_step(t, action, world, rec, -1)
        nxt = scripted_act(world.obs, entries, params, bounds, tour, pos)
        if nxt < 0:
            return t, action, EXIT_AGENT, reward
        action = nxt
        _record_position(t, world, rec)
        t += 1
    return t, action, EXIT_DONE, 0.0


_STEP = tuple(rec for _, rec in records.STEP_RECORDS)
run_macro_q_flat = flat_entry(__file__, __name__, "run_macro_q_flat", "t, end, action",
                              run_macro_q, World, Recorder, Acquire, *_STEP)  # fmt: skip
"""``run_macro_q`` with every record's arrays one by one."""


@kernel
def _run_scripted_entry(t, end, action, entries, params, bounds, tour, pos, world, rec):
    return run_scripted(t, end, action, world, rec, entries, params, bounds, tour, pos)


run_scripted_flat = flat_entry(__file__, __name__, "run_scripted_flat",
                               "t, end, action, entries, params, bounds, tour, pos",
                               _run_scripted_entry, World, Recorder)  # fmt: skip
"""``run_scripted`` with the records' arrays one by one."""
