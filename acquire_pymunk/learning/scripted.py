"""``ScriptedForager``: a hand-written controller with no learning, the ceiling on the plots."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.features import FORWARD_ARC_DEG
from acquire_pymunk.learning.interface import checked_observation, checked_reward
from acquire_pymunk.learning.kernels.loop import run_scripted_flat
from acquire_pymunk.learning.kernels.steer import scripted_act
from acquire_pymunk.learning.options import MacroRecord
from acquire_pymunk.scenario import SIDE_NAMES, Scenario

__all__ = ["CRUISE_SPEED", "TURN_GAIN", "ScriptedForager", "room_tour"]

TURN_GAIN = 0.5
"""The controller's desired angular velocity per radian of bearing error (1/step)."""
CRUISE_SPEED = 0.45
"""The controller's speed when its target is straight ahead (ft/step)."""


def room_tour(scenario: Scenario, start: int | None = None) -> np.ndarray:
    """A closed walk through every room of ``scenario`` and the side each step leaves by.

    From ``start`` (default the robot's start room) it goes to the nearest room not yet visited
    (fewest doorways on the way; the lowest index on a tie), and from the last back to the start:
    ``(2, L)`` int64, the rooms in the order walked and the side (``scenario.DOOR_SIDES``) of the
    doorway that leads on to the next. In the 3 × 3 grid it walks 12 rooms (the shortest closed
    walk has 10: the grid has no cycle through all nine).

    >>> from acquire_pymunk import load_scenario
    >>> room_tour(load_scenario("three_rooms")).tolist()
    [[0, 1, 2, 1], [0, 0, 2, 2]]
    """
    if start is None:
        start = scenario.room_at(*scenario.robot.start)
    exits: dict[tuple[int, int], int] = {}
    for r, (doors, sides) in enumerate(
        zip(scenario.room_doors, scenario.room_door_sides, strict=True)
    ):
        for d, side in zip(doors, sides, strict=True):
            a, b = scenario.door_openings[d].rooms
            exits.setdefault((r, b if a == r else a), side)
    walk, seen = [start], {start}
    while True:
        path = _nearest(walk[-1], exits, lambda r: r not in seen)
        if path is None:  # everything reachable is seen: back to the start
            path = _nearest(walk[-1], exits, lambda r: r == start) if walk[-1] != start else []
            walk.extend(path)
            break
        walk.extend(path)
        seen.update(path)
    rooms = walk[:-1] if len(walk) > 1 else walk
    sides = [exits[(a, b)] for a, b in itertools.pairwise(walk)] or [0]
    return np.array([rooms, sides], dtype=np.int64)


def _nearest(room: int, exits: dict, wanted: Callable[[int], bool]) -> list[int] | None:
    """The rooms after ``room`` on a shortest way (breadth first, lowest index first) to the
    nearest room that is ``wanted``; None if none can be reached."""
    back, frontier = {room: room}, [room]
    while frontier:
        nxt = []
        for r in frontier:
            for b in sorted(b for a, b in exits if a == r):
                if b in back:
                    continue
                back[b] = r
                if wanted(b):
                    path = [b]
                    while back[path[-1]] != room:
                        path.append(back[path[-1]])
                    return path[::-1]
                nxt.append(b)
        frontier = nxt
    return None


@dataclass
class ScriptedForager:
    """Steer to the food when it is in the robot's room, else to the next doorway of a tour of
    the rooms (or, with no tour, to the nearest doorway); no learning.

    A proportional controller on the bearing (``kernels.steer.scripted_act``): it turns until the target
    is ahead, then accelerates to a cruising speed that drops when the target is off to the side
    or a wall is close ahead. The tour (:func:`room_tour`) needs the side sensors
    (``SensorSpec.door_sides``), which tell a room's doorways apart; without them the forager
    steers to the nearest doorway, which in a room of several doors is often the one it came in by.

    Args:
        names: the observation's entry names.
        turn_gain: desired angular velocity per radian of bearing error.
        cruise_speed: speed when the target is straight ahead, ft/step.
        ahead_sonar: the sonar that says a wall is close ahead (default ``sonar_0`` where the
            robot has one; with none, the controller does not slow down for walls).
        bounds: ``(2, entries)``, the range it accepts of each entry (``agents.admissible_bounds``;
            default: any finite number).
        tour: ``(2, L)``, the rooms of a closed walk and the side each leaves by
            (:func:`room_tour`); default none. It is followed only if the observation has the
            side sensors.
    """

    names: tuple[str, ...]
    turn_gain: float = TURN_GAIN
    cruise_speed: float = CRUISE_SPEED
    ahead_sonar: str | None = None
    bounds: np.ndarray | None = None
    tour: np.ndarray | None = None
    macros: list[MacroRecord] = field(default_factory=list)
    running_macro: int = -1

    def __post_init__(self) -> None:
        n = self.names
        ahead = self.ahead_sonar or ("sonar_0" if "sonar_0" in n else None)
        sides = n.index(SIDE_NAMES[0]) if SIDE_NAMES[0] in n else -1
        self.entries = np.array(
            [n.index(k) for k in ("food_visible", "food_bearing", "door_bearing", "speed",
                                  "angular_velocity", "food_eaten_in_room")]
            + [n.index(ahead) if ahead is not None else -1, n.index("room"), sides,
               *self._flank(n)],
            dtype=np.int64,
        )  # fmt: skip
        """The entries the controller reads (``kernels.steer.S_*``)."""
        if self.tour is None:
            self.tour = np.zeros((2, 0), dtype=np.int64)
        self.tour = np.array(self.tour, dtype=np.int64).reshape(2, -1)
        self._started = False
        self.memory = np.zeros(3, dtype=np.int64)
        """The controller's memory (``kernels.steer.P_*``): where the robot is on the tour, and
        an escape from a wall under way."""
        self.params = np.array([self.turn_gain, self.cruise_speed], dtype=np.float64)
        if self.bounds is None:
            big = np.finfo(np.float64).max
            self.bounds = np.array([[-big] * len(n), [big] * len(n)])

    @staticmethod
    def _flank(names: tuple[str, ...]) -> tuple[int, int]:
        """The forward sonars nearest 30° left and right of the heading (-1 for none): which
        side a wall it ran into is on."""
        out = []
        for sign in (1.0, -1.0):
            best, where = math.inf, -1
            for i, n in enumerate(names):
                if n.startswith("sonar_"):
                    b = float(n[len("sonar_") :]) * sign
                    if 0.0 < b <= FORWARD_ARC_DEG and abs(b - 30.0) < best:
                        best, where = abs(b - 30.0), i
            out.append(where)
        return out[0], out[1]

    def seed(self, seed: np.random.SeedSequence | int) -> None:
        """Nothing to seed (the controller is deterministic); a new run forgets the last one's
        place on the tour and any escape under way."""
        self.memory[:] = 0

    def start(self, obs: np.ndarray) -> int:
        """First action."""
        action = self._act(obs)
        self._started = True
        return action

    def step(self, reward: float, obs: np.ndarray) -> int:
        """Next action (no learning; the reward must still be a finite number).

        Raises:
            ConfigError: before ``start``, or for a reward or observation that is not one.
        """
        if not self._started:
            raise ConfigError("step", "before start", "call start(obs) first")
        checked_reward(reward)
        return self._act(obs)

    def loop_chunk(self) -> Callable[..., tuple] | None:
        """Steps of a run in compiled code (``kernels.loop.run_scripted``; see
        ``learning.run``); ``None`` for a subclass that changed the controller."""
        cls = type(self)
        if cls.step is not ScriptedForager.step or cls._act is not ScriptedForager._act:
            return None
        return self._chunk

    def _chunk(self, t: int, end: int, action: int, world: tuple, recorder: tuple) -> tuple:
        return run_scripted_flat(t, end, action, self.entries, self.params, self.bounds,
                                 self.tour, self.memory, *world, *recorder)  # fmt: skip

    def loop_refill(self) -> None:
        """Nothing to refill: the controller draws no random numbers."""

    def loop_synced(self) -> None:
        """Nothing to bring up to date."""

    def _act(self, obs: np.ndarray) -> int:
        obs = checked_observation(obs, self.bounds, self.names)
        return int(scripted_act(obs, self.entries, self.params, self.bounds, self.tour,
                                self.memory))  # fmt: skip
