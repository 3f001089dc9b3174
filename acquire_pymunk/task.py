"""The foraging task: food, reward and the robot's egocentric sensors (``docs/design.md``).

The task sits on a :class:`~acquire_pymunk.backends.Simulator` and knows nothing of its physics: the
sonars are the simulator's ray casts (Pymunk segment queries on the Pymunk backend).

The observation is a float64 vector whose entries are named by :func:`observation_names`:

=====================  ==========================================================================
``sonar_<deg>``         distance to the nearest wall at that bearing, capped at ``sonar_range``
``door_distance``       distance to the centre of the nearest doorway of the current room
``door_bearing``        its egocentric bearing, radians in (−π, π], positive to the left
``food_visible``        1 when the food is within ``food_range`` (walls do not hide it), else 0
``food_distance``       distance to the food when visible, else ``food_range``
``food_bearing``        its bearing when visible, else 0
``food_slice_<k>``      ``1 − distance/food_range`` in the π/4 slice holding the food's bearing
``room``                index of the current room
``food_eaten_in_room``  1 when the food is in another room than the robot, else 0
``speed``               v
``angular_velocity``    θ̇
=====================  ==========================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from acquire_pymunk.backends import Simulator, start_state
from acquire_pymunk.dynamics import TWO_PI, RobotState
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.scenario import RespawnRule, Scenario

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

N_FOOD_SLICES = 8
SLICE_WIDTH = TWO_PI / N_FOOD_SLICES


def wrap_bearing(angle: float) -> float:
    """Wrap an angle to (−π, π].

    >>> wrap_bearing(math.pi), wrap_bearing(-math.pi), round(wrap_bearing(3 * math.pi / 2), 12)
    (3.141592653589793, 3.141592653589793, -1.570796326795)
    """
    angle = math.remainder(angle, TWO_PI)  # in [−π, π], exact
    return math.pi if angle <= -math.pi else angle


@dataclass(frozen=True)
class SensorBlock:
    """A run of observation entries that one sensor writes."""

    key: str
    """What the block is (its offset is looked up by this)."""
    names: tuple[str, ...]
    low: tuple[float, ...]
    """True lower bound of each entry."""
    high: tuple[float, ...]
    """True upper bound of each entry."""


@dataclass(frozen=True)
class ObservationLayout:
    """The observation, written once: its sensor blocks, in order (``docs/design.md``, "Observation").

    Names, bounds and every block's offset derive from :attr:`blocks`; the task writes each block
    at its offset (:meth:`ForagingTask.observe`).

    >>> from acquire_pymunk import load_scenario
    >>> layout = observation_layout(load_scenario("two_rooms"))
    >>> [b.key for b in layout.blocks], layout.offset("door"), len(layout.names)
    (['sonars', 'door', 'food', 'food_slices', 'place', 'motion'], 5, 22)
    """

    blocks: tuple[SensorBlock, ...]

    @property
    def names(self) -> tuple[str, ...]:
        """Every entry's name, in order."""
        return tuple(n for b in self.blocks for n in b.names)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """True lower and upper bounds of every entry."""
        low = [v for b in self.blocks for v in b.low]
        high = [v for b in self.blocks for v in b.high]
        return np.array(low), np.array(high)

    def offset(self, key: str) -> int:
        """Index of the first entry of block ``key``."""
        start = 0
        for b in self.blocks:
            if b.key == key:
                return start
            start += len(b.names)
        raise KeyError(key)


def observation_layout(scenario: Scenario) -> ObservationLayout:
    """The sensor blocks of ``scenario``'s robot (the table in the module docstring)."""
    sn, dyn = scenario.sensors, scenario.dynamics
    diagonal = scenario.diagonal
    n_sonar, pi = len(sn.sonar_bearings_deg), math.pi
    slices = tuple(f"food_slice_{k}" for k in range(N_FOOD_SLICES))
    return ObservationLayout(
        (
            SensorBlock("sonars", sn.sonar_names, (0.0,) * n_sonar, (sn.sonar_range,) * n_sonar),
            SensorBlock("door", ("door_distance", "door_bearing"), (0.0, -pi), (diagonal, pi)),
            SensorBlock(
                "food",
                ("food_visible", "food_distance", "food_bearing"),
                (0.0, 0.0, -pi),
                (1.0, sn.food_range, pi),
            ),
            SensorBlock("food_slices", slices, (0.0,) * N_FOOD_SLICES, (1.0,) * N_FOOD_SLICES),
            SensorBlock(
                "place",
                ("room", "food_eaten_in_room"),
                (0.0, 0.0),
                (float(scenario.n_rooms - 1), 1.0),
            ),
            SensorBlock(
                "motion",
                ("speed", "angular_velocity"),
                (0.0, -dyn.max_angular_speed),
                (dyn.max_speed, dyn.max_angular_speed),
            ),
        )
    )


def observation_names(scenario: Scenario) -> tuple[str, ...]:
    """Names of the observation entries, in order (``docs/design.md``, "Observation").

    >>> from acquire_pymunk import load_scenario
    >>> observation_names(load_scenario("two_rooms"))[:7]
    ('sonar_0', 'sonar_30', 'sonar_-30', 'sonar_-135', 'sonar_135', 'door_distance', 'door_bearing')
    """
    return observation_layout(scenario).names


def observation_bounds(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """True lower and upper bounds of every observation entry."""
    return observation_layout(scenario).bounds


class ForagingTask:
    """Food, reward and sensors over a simulator.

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
        self._n_sonar = len(s.sensors.sonar_bearings_deg)
        self._bearings = np.array(s.sensors.sonar_bearings)
        self._angles = np.empty(self._n_sonar)
        self._sonar_range = s.sensors.sonar_range
        self._food_range = s.sensors.food_range
        self._eat_radius = s.food.eat_radius
        self._eat_radius2 = self._eat_radius * self._eat_radius
        self._room_boxes = tuple((*r.min, *r.max) for r in s.rooms)
        self._door_centres = tuple(
            tuple(s.door_openings[d].center for d in doors) for doors in s.room_doors
        )
        self._i_door = layout.offset("door")
        self._i_food = layout.offset("food")
        self._i_slice = layout.offset("food_slices")
        self._i_room = layout.offset("place")
        self._i_motion = layout.offset("motion")
        self.obs = np.zeros(self.n_obs)
        self._sonar = self.obs[: self._n_sonar]
        self._lit = -1  # the food slice that is non-zero, if any (the others stay 0)
        self.room = 0
        self.food = s.food.start
        self.food_room = 0
        self.collided = False
        self.ate = False
        self._rng: np.random.Generator = np.random.default_rng(0)

    def __setstate__(self, state: dict) -> None:
        # a pickled view comes back as a copy: point the sonar slice at the observation again
        self.__dict__.update(state)
        self._sonar = self.obs[: self._n_sonar]

    # ---- episode control ---------------------------------------------------------------------
    def reset(
        self,
        rng: np.random.Generator,
        state: RobotState | None = None,
        food: tuple[float, float] | None = None,
    ) -> np.ndarray:
        """Place robot and food, and return the first observation (the task's own buffer).

        Args:
            rng: the generator food respawns draw from (the environment's ``np_random``).
            state: the robot's state; default the scenario's start pose at rest.
            food: the food's position; default the scenario's first food position.
        """
        if food is None:
            food = self.scenario.food.start
        fx, fy = (float(food[0]), float(food[1]))
        if not all(math.isfinite(v) for v in (fx, fy)) or not self.scenario.inside(fx, fy):
            raise ConfigError("food", [fx, fy], "must be a point inside the world")
        self.sim.reset(state if state is not None else start_state(self.scenario))  # checks it
        self._rng = rng
        self.collided = self.ate = False
        x, y = self.sim.state[:2]
        self.room = self._room_of(x, y, None)
        self._place_food(fx, fy)
        return self.observe()

    def advance(self, action: int) -> float:
        """Advance the world one step with a primitive action; eat and respawn food.

        Returns the reward and sets :attr:`collided` and :attr:`ate` (the hot path of a run)."""
        self.collided = collided = self.sim.step(action)
        x, y = self.sim.position
        if not collided:  # a reverted step stays in its room
            x0, y0, x1, y1 = self._room_boxes[self.room]
            if not (x0 <= x <= x1 and y0 <= y <= y1):
                self.room = self._room_of(x, y, self.room)
        dx, dy = self.food[0] - x, self.food[1] - y
        self.ate = ate = dx * dx + dy * dy <= self._eat_radius2
        if ate:
            self._respawn()
            return 1.0
        return 0.0

    # ---- sensors -----------------------------------------------------------------------------
    def observe(self) -> np.ndarray:
        """Compute the observation into the task's buffer and return it."""
        obs = self.obs
        x, y, theta, v, omega = self.sim.state
        np.add(self._bearings, theta, out=self._angles)
        self.sim.cast_rays(self._angles, self._sonar_range, out=self._sonar)
        hypot, atan2 = math.hypot, math.atan2
        # nearest doorway of the current room
        best = math.inf
        bx = by = 0.0
        for cx, cy in self._door_centres[self.room]:
            d = hypot(cx - x, cy - y)
            if d < best:
                best, bx, by = d, cx, cy
        i = self._i_door
        obs[i] = best
        obs[i + 1] = wrap_bearing(atan2(by - y, bx - x) - theta) if best > 0.0 else 0.0
        # food
        fx, fy = self.food
        dist = hypot(fx - x, fy - y)
        i = self._i_food
        j = self._i_slice
        if self._lit >= 0:
            obs[self._lit] = 0.0
            self._lit = -1
        if dist <= self._food_range:
            bearing = wrap_bearing(atan2(fy - y, fx - x) - theta) if dist > 0.0 else 0.0
            obs[i] = 1.0
            obs[i + 1] = dist
            obs[i + 2] = bearing
            k = min(int((bearing % TWO_PI) // SLICE_WIDTH), N_FOOD_SLICES - 1)
            self._lit = j + k
            obs[j + k] = 1.0 - dist / self._food_range
        else:
            obs[i] = 0.0
            obs[i + 1] = self._food_range
            obs[i + 2] = 0.0
        i = self._i_room
        obs[i] = self.room
        obs[i + 1] = 1.0 if self.food_room != self.room else 0.0
        i = self._i_motion
        obs[i] = v
        obs[i + 1] = omega
        return obs

    # ---- food --------------------------------------------------------------------------------
    def _room_of(self, x: float, y: float, previous: int | None) -> int:
        room = self.scenario.room_at(x, y, previous)
        if room is None:  # pragma: no cover - the dynamics keep the robot inside
            raise RuntimeError(f"robot centre ({x}, {y}) left the world")
        return room

    def _place_food(self, fx: float, fy: float) -> None:
        self.food = (fx, fy)
        room = self.scenario.room_at(fx, fy, self.room)
        assert room is not None
        self.food_room = room

    def _respawn(self) -> None:
        others = [r for r in range(self.scenario.n_rooms) if r != self.room]
        index = others[int(self._rng.integers(len(others)))]
        target = self.scenario.rooms[index]
        if self.scenario.food.respawn is RespawnRule.ROOM_CENTRE:
            fx, fy = target.centre
        else:
            margin = 2.0 * self.scenario.robot.radius
            fx = float(self._rng.uniform(target.min[0] + margin, target.max[0] - margin))
            fy = float(self._rng.uniform(target.min[1] + margin, target.max[1] - margin))
        self.food = (fx, fy)
        self.food_room = index
