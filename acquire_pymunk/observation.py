"""The robot's observation: its sensor blocks, their entries' names and bounds (``docs/design.md``).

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
``door_<side>_*``       with ``sensors.door_sides``, per side of the current room (``east``,
                        ``north``, ``west``, ``south``): ``_distance`` and ``_bearing`` of its
                        nearest doorway; the world's diagonal and 0 on a side without one
``range_<side>``        with ``sensors.compass``, the distance to the nearest wall due ``east``,
                        ``north``, ``west`` and ``south`` (world frame), capped at ``sonar_range``
``heading``             with ``sensors.compass``, θ, radians in [0, 2π)
``came_from``           with ``sensors.came_from``, the index of the room the robot was in before
                        the current one (the start room until it first leaves it)
=====================  ==========================================================================
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from acquire_pymunk._world import N_FOOD_SLICES
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.scenario import COMPASS_NAMES, COMPASS_RANGES, DOOR_SIDES, SIDE_NAMES, Scenario

__all__ = [
    "ObservationLayout",
    "SensorBlock",
    "observation_bounds",
    "observation_layout",
    "observation_names",
]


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
    turns: tuple[bool, ...] = ()
    """Per entry, whether it turns with the robot: at a given place its value depends on the
    heading (an egocentric bearing, a sonar). Empty: no entry does. Discovery builds ``progress``
    subgoals only of entries that do not (``progress.progress_entries``)."""

    def __post_init__(self) -> None:
        if self.turns and len(self.turns) != len(self.names):
            raise ConfigError(f"{self.key}.turns", self.turns, f"needs one flag per {self.names}")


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

    @property
    def turns(self) -> np.ndarray:
        """Per entry, whether it turns with the robot (``SensorBlock.turns``)."""
        return np.array(
            [t for b in self.blocks for t in (b.turns or (False,) * len(b.names))], dtype=bool
        )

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
    sides = () if not sn.door_sides else (
        SensorBlock(
            "door_sides",
            SIDE_NAMES,
            (0.0, -pi) * len(DOOR_SIDES),
            (diagonal, pi) * len(DOOR_SIDES),
            turns=(False, True) * len(DOOR_SIDES),
        ),
    )  # fmt: skip
    compass = () if not sn.compass else (
        SensorBlock(
            "compass",
            COMPASS_NAMES,
            (0.0,) * len(COMPASS_NAMES),
            (*(sn.sonar_range,) * len(COMPASS_RANGES), 2.0 * pi),
            turns=(*(False,) * len(COMPASS_RANGES), True),
        ),
    )  # fmt: skip
    memory = () if not sn.came_from else (
        SensorBlock("memory", ("came_from",), (0.0,), (float(scenario.n_rooms - 1),)),
    )  # fmt: skip
    return ObservationLayout(
        (
            SensorBlock(
                "sonars",
                sn.sonar_names,
                (0.0,) * n_sonar,
                (sn.sonar_range,) * n_sonar,
                turns=(True,) * n_sonar,
            ),
            SensorBlock(
                "door",
                ("door_distance", "door_bearing"),
                (0.0, -pi),
                (diagonal, pi),
                turns=(False, True),
            ),
            SensorBlock(
                "food",
                ("food_visible", "food_distance", "food_bearing"),
                (0.0, 0.0, -pi),
                (1.0, sn.food_range, pi),
                turns=(False, False, True),
            ),
            SensorBlock(
                "food_slices",
                slices,
                (0.0,) * N_FOOD_SLICES,
                (1.0,) * N_FOOD_SLICES,
                turns=(True,) * N_FOOD_SLICES,
            ),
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
            *sides,  # after the paper's, so a robot with them reads every other entry where it was
            *compass,
            *memory,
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
