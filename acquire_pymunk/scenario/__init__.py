"""Scenarios: world geometry, robot, dynamics, food and sensors, loaded from TOML and validated.

A scenario lists rooms (axis-aligned rectangles), doors (openings in a wall two rooms share) and
obstacles (solid blocks inside rooms); walls are derived from them, never listed. Every object validates itself at construction, and
:func:`load_scenario` attributes any error to its file and field, so nothing starts from a bad file.

>>> s = load_scenario("two_rooms")
>>> [r.name for r in s.rooms], s.doors[0].center, len(s.walls)
(['A', 'B'], (10.0, 5.0), 6)
>>> n_room_scenario(4, layout="grid").n_doors
4
"""

from acquire_pymunk.scenario.food import (
    MAX_PHASE_STEPS,
    MAX_PHASES,
    FoodPhase,
    FoodSpec,
    RespawnRule,
    food_schedule,
)
from acquire_pymunk.scenario.generator import n_room_scenario
from acquire_pymunk.scenario.io import (
    bundled_scenario_dir,
    bundled_scenarios,
    load_scenario,
    scenario_from_dict,
    scenario_to_toml,
)
from acquire_pymunk.scenario.model import Scenario
from acquire_pymunk.scenario.parts import (
    COMPASS_NAMES,
    COMPASS_RANGES,
    DOOR_SIDES,
    MAX_COORDINATE,
    MAX_LENGTH,
    MAX_ROOMS,
    MAX_SONARS,
    SIDE_NAMES,
    Door,
    DoorOpening,
    Layout,
    Obstacle,
    Point,
    RobotSpec,
    Room,
    SensorSpec,
    needs_compass,
    needs_side_sensors,
)

__all__ = [
    "COMPASS_NAMES",
    "COMPASS_RANGES",
    "DOOR_SIDES",
    "MAX_COORDINATE",
    "MAX_LENGTH",
    "MAX_PHASES",
    "MAX_PHASE_STEPS",
    "MAX_ROOMS",
    "MAX_SONARS",
    "SIDE_NAMES",
    "Door",
    "DoorOpening",
    "FoodPhase",
    "FoodSpec",
    "Layout",
    "Obstacle",
    "Point",
    "RespawnRule",
    "RobotSpec",
    "Room",
    "Scenario",
    "SensorSpec",
    "bundled_scenario_dir",
    "bundled_scenarios",
    "food_schedule",
    "load_scenario",
    "n_room_scenario",
    "needs_compass",
    "needs_side_sensors",
    "scenario_from_dict",
    "scenario_to_toml",
]
