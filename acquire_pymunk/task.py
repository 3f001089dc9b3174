"""The foraging task: food, reward and the robot's egocentric sensors (``docs/design.md``).

The task sits on a :class:`~acquire_pymunk.backends.Simulator` and knows nothing of its physics: the
sonars are the simulator's ray casts (Pymunk segment queries on the Pymunk backend). Its rules are
compiled (``acquire_pymunk._world``): one call steps the physics, the food and every sensor. The
observation it writes is ``acquire_pymunk.observation``'s (its entries, names and bounds).
"""

from __future__ import annotations

import math

import numpy as np

from acquire_pymunk import _world as W
from acquire_pymunk._world import N_FOOD_SLICES, wrap_bearing
from acquire_pymunk.backends import Simulator, start_state
from acquire_pymunk.dynamics import RobotState
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.rng import RandomStream
from acquire_pymunk.observation import (
    ObservationLayout,
    SensorBlock,
    observation_bounds,
    observation_layout,
    observation_names,
)
from acquire_pymunk.scenario import (
    COMPASS_RANGES,
    RespawnRule,
    Scenario,
)

__all__ = [
    "N_FOOD_SLICES",
    "ForagingTask",
    "ObservationLayout",
    "SensorBlock",
    "observation_bounds",
    "observation_layout",
    "observation_names",
    "wrap_bearing",
]


class ForagingTask:
    """Food, reward and sensors over a simulator.

    The state lives in :attr:`world` (``_world.World``), which the compiled step reads and
    writes; the attributes below are views of it.

    Args:
        sim: the simulator (its scenario is the task's world).
    """

    def __init__(self, sim: Simulator) -> None:
        self.sim = sim
        s = sim.scenario
        self.scenario = s
        layout = observation_layout(s)
        self.layout = layout
        self.names = layout.names
        self.n_obs = len(self.names)
        self.obs = np.zeros(self.n_obs)
        self._draws = s.n_rooms > 2 or s.food.respawn is not RespawnRule.ROOM_CENTRE
        """Whether a respawn draws random numbers (two rooms and their centres draw none)."""
        self._generator: np.random.Generator | None = None
        self._stream = RandomStream(0)
        self._constants = _constants(s, sim)
        self.world = self._build()

    def _build(self) -> W.World:
        """The world record around the simulator's state and the task's buffers."""
        c, layout = self._constants, self.layout
        ints = np.zeros(W.N_WORLD_INT, dtype=np.int64)
        ints[W.W_BACKEND] = _backend_code(self.sim)
        ints[W.W_LIT] = -1
        ints[W.W_RESPAWN] = (
            W.RESPAWN_CENTRE
            if self.scenario.food.respawn is RespawnRule.ROOM_CENTRE
            else W.RESPAWN_UNIFORM
        )
        for slot, key in ((W.W_I_DOOR, "door"), (W.W_I_FOOD, "food"),
                          (W.W_I_SLICE, "food_slices"), (W.W_I_PLACE, "place"),
                          (W.W_I_MOTION, "motion")):  # fmt: skip
            ints[slot] = layout.offset(key)
        sn = self.scenario.sensors
        ints[W.W_I_SIDES] = layout.offset("door_sides") if sn.door_sides else -1
        ints[W.W_I_COMPASS] = layout.offset("compass") if sn.compass else -1
        ints[W.W_I_MEMORY] = layout.offset("memory") if sn.came_from else -1
        ints[W.W_N_SONAR] = len(sn.sonar_bearings)
        floats = c["floats"].copy()
        fx, fy = self.scenario.food.start
        floats[W.V_FOOD_X], floats[W.V_FOOD_Y] = fx, fy
        pointers = getattr(self.sim, "pointers", None)
        return W.World(
            ints, floats, self.sim.state_array, c["actions"], c["walls"],
            pointers if pointers is not None else np.zeros(1, dtype=np.int64),
            getattr(self.sim, "info", np.zeros((2, 6))), c["sonar"].copy(), c["rooms"],
            c["phases"], c["doors"], c["room_doors"], self.obs, self._stream.raw, self._stream.state,
        )  # fmt: skip

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["world"] = None  # rebuilt around the unpickled simulator's pointers
        state["_values"] = (self.world.ints.copy(), self.world.floats.copy())
        return state

    def __setstate__(self, state: dict) -> None:
        ints, floats = state.pop("_values")
        self.__dict__.update(state)
        self.world = self._build()
        self.world.ints[W.W_ROOM :] = ints[W.W_ROOM :]
        self.world.floats[:] = floats

    # ---- views of the world record -------------------------------------------------------------
    @property
    def room(self) -> int:
        """Index of the robot's room."""
        return int(self.world.ints[W.W_ROOM])

    @property
    def food(self) -> tuple[float, float]:
        """The food's position, feet."""
        f = self.world.floats
        return float(f[W.V_FOOD_X]), float(f[W.V_FOOD_Y])

    @property
    def food_room(self) -> int:
        """Index of the food's room."""
        return int(self.world.ints[W.W_FOOD_ROOM])

    @property
    def phase(self) -> int:
        """Index of the food's phase (``FoodSpec.phases``; 0 for food that does not move)."""
        return int(self.world.ints[W.W_PHASE])

    @property
    def collided(self) -> bool:
        """Whether the last step collided (and was reverted)."""
        return bool(self.world.ints[W.W_COLLIDED])

    @property
    def ate(self) -> bool:
        """Whether the last step ate the food."""
        return bool(self.world.ints[W.W_ATE])

    @property
    def compiled(self) -> bool:
        """Whether one compiled call steps the physics and the task (else the simulator's Python
        step and ray casts run between the compiled rules)."""
        return int(self.world.ints[W.W_BACKEND]) != W.BACKEND_PYTHON

    @property
    def draws(self) -> bool:
        """Whether a respawn draws from the random stream (``stream`` then must be kept filled)."""
        return self._draws

    @property
    def stream(self) -> RandomStream:
        """The food's random stream (over the generator ``reset`` was given)."""
        return self._stream

    # ---- episode control ---------------------------------------------------------------------
    def reset(
        self,
        rng: np.random.Generator,
        state: RobotState | None = None,
        food: tuple[float, float] | None = None,
    ) -> np.ndarray:
        """Place robot and food, and return the first observation (the task's own buffer).

        Args:
            rng: the generator food respawns draw from (the environment's ``np_random``; its
                outputs are read ahead, a block at a time, where respawns draw at all).
            state: the robot's state; default the scenario's start pose at rest.
            food: the food's position; default the scenario's first food position.
        """
        if food is None:
            food = self.scenario.food.start
        fx, fy = (float(food[0]), float(food[1]))
        if not all(math.isfinite(v) for v in (fx, fy)) or not self.scenario.inside(fx, fy):
            raise ConfigError("food", [fx, fy], "must be a point inside the world")
        if self._draws and rng is not self._generator:
            stream = RandomStream(rng.bit_generator)  # checks the generator first
            self._generator, self._stream = rng, stream
            self.world = self._build()
        self.sim.reset(state if state is not None else start_state(self.scenario))  # checks it
        if self._draws:
            self._stream.reserve()
        wi, wf = self.world.ints, self.world.floats
        wi[W.W_COLLIDED] = wi[W.W_ATE] = wi[W.W_STEP] = wi[W.W_PHASE] = wi[W.W_SHIFTED] = 0
        wi[W.W_PHASE_END] = self.world.phases[0, 0] if len(self.world.phases) else 0
        x, y = self.sim.position
        wi[W.W_ROOM] = wi[W.W_CAME_FROM] = self._room_of(x, y)
        wf[W.V_FOOD_X], wf[W.V_FOOD_Y] = fx, fy
        wi[W.W_FOOD_ROOM] = self._room_of(fx, fy)
        return self.observe()

    def step(self, action: int) -> float:
        """:meth:`advance` and :meth:`observe` in one call; the reward (the observation is in
        :attr:`obs`)."""
        if self.world.ints[W.W_BACKEND] == W.BACKEND_PYTHON:
            reward = self.advance(action)
            self.observe()
            return reward
        reward = W.env_step_flat(action, *self.world)
        if self._draws and (reward or self.world.ints[W.W_SHIFTED]):
            self._stream.reserve()
        return reward

    def advance(self, action: int) -> float:
        """Advance the world one step with a primitive action; eat and respawn food.

        Returns the reward and sets :attr:`collided` and :attr:`ate`."""
        reward = W.after_move_flat(self.sim.step(action), *self.world)
        if self._draws and (reward or self.world.ints[W.W_SHIFTED]):
            self._stream.reserve()
        return reward

    # ---- sensors -----------------------------------------------------------------------------
    def observe(self) -> np.ndarray:
        """Compute the observation into the task's buffer and return it."""
        w, n, reach = self.world, int(self.world.ints[W.W_N_SONAR]), self._constants["sonar_range"]
        np.add(w.sonar[0, :n], self.sim.state_array[2], out=w.sonar[1, :n])
        self.sim.cast_rays(w.sonar[1, :n], reach, out=self.obs[:n])
        i = int(w.ints[W.W_I_COMPASS])
        if i >= 0:
            self.sim.cast_rays(w.sonar[1, n:], reach, out=self.obs[i : i + len(COMPASS_RANGES)])
        W.sense_flat(*w)
        return self.obs

    def _room_of(self, x: float, y: float) -> int:
        room = self.scenario.room_at(x, y)
        if room is None:  # pragma: no cover - checked before
            raise RuntimeError(f"({x}, {y}) lies outside every room")
        return room


def _backend_code(sim: Simulator) -> int:
    """Who moves the robot in the compiled step (``_world.BACKEND_*``)."""
    if getattr(sim, "compiled", False):
        return W.BACKEND_CHIPMUNK
    if getattr(sim, "kernels", False):
        return W.BACKEND_ANALYTIC
    return W.BACKEND_PYTHON


def _food_rooms(s: Scenario) -> np.ndarray:
    """1.0 for each room food may reappear in (``FoodSpec.rooms``; every room if none named)."""
    if not s.food.rooms:
        return np.ones(len(s.rooms))
    return np.array([float(r.name in s.food.rooms) for r in s.rooms])


def _phases(s: Scenario) -> np.ndarray:
    """The food's schedule as the compiled step reads it (``World.phases``)."""
    names = [r.name for r in s.rooms]
    table = np.zeros((len(s.food.phases), 1 + len(names)), dtype=np.int64)
    for i, phase in enumerate(s.food.phases):
        table[i, 0] = phase.steps
        table[i, 1:] = [name in phase.rooms for name in names]
    return table


def _constants(s: Scenario, sim: Simulator) -> dict:
    """The world record's constant arrays (shared, never written)."""
    dyn, sn = s.dynamics, s.sensors
    floats = np.zeros(W.N_WORLD_FLOAT)
    floats[W.V_KEEP] = 1.0 - dyn.friction
    floats[W.V_MAX_SPEED], floats[W.V_CAP] = dyn.max_speed, dyn.max_angular_speed
    floats[W.V_RADIUS] = s.robot.radius
    floats[W.V_SONAR_RANGE], floats[W.V_FOOD_RANGE] = sn.sonar_range, sn.food_range
    floats[W.V_EAT2] = s.food.eat_radius * s.food.eat_radius
    floats[W.V_MARGIN] = 2.0 * s.robot.radius
    floats[W.V_DIAGONAL] = s.diagonal
    # the compass's world-frame rays after the sonars, one per side (east, north, west, south)
    rays = (
        *sn.sonar_bearings,
        *(k * math.pi / 2 for k in range(len(COMPASS_RANGES)) if sn.compass),
    )
    centres = [
        (*s.door_openings[d].center, side)
        for doors, sides in zip(s.room_doors, s.room_door_sides, strict=True)
        for d, side in zip(doors, sides, strict=True)
    ]
    return {
        "floats": floats,
        "actions": np.array(dyn.action_table, dtype=np.float64),
        "walls": s.wall_set.packed,
        "sonar": np.array([rays, rays], dtype=np.float64),
        "rooms": np.ascontiguousarray(np.column_stack([s.room_boxes, _food_rooms(s)])),
        "phases": _phases(s),
        "doors": np.array(centres, dtype=np.float64).reshape(-1, 3),
        "room_doors": np.cumsum([0, *(len(d) for d in s.room_doors)]).astype(np.int64),
        "sonar_range": sn.sonar_range,
    }
