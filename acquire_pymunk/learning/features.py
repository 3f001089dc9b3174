"""The feature sets: the paper's Table 2 and its variants for the main values, and the macros'
own tilings, each a :class:`~acquire_pymunk.learning.tiles.FeatureSpec` built from a scenario's
sensors (the tile coding itself is ``learning.tiles``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, get_args

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.tiles import FeatureSpec, TilingSpec
from acquire_pymunk.scenario import (
    DOOR_SIDES,
    SIDE_NAMES,
    SensorSpec,
    needs_side_sensors,
)

__all__ = [
    "FORWARD_ARC_DEG",
    "MACRO_FEATURES",
    "MAIN_FEATURES",
    "MacroFeatures",
    "MainFeatures",
    "SonarRoles",
    "macro_features",
    "main_features",
    "paper_features",
]


def _ranges(sonar_names: tuple[str, ...], sonar_cap: float) -> dict[str, tuple[float, float]]:
    """Ranges of the continuous observation entries for 10 ft rooms (values beyond are clipped)."""
    pi = math.pi
    return {
        **{n: (0.0, sonar_cap) for n in sonar_names},
        "door_distance": (0.0, 10.0),
        "door_bearing": (-pi, pi),
        "speed": (0.0, 0.5),
        "angular_velocity": (-pi / 8, pi / 8),
        **{f"food_slice_{k}": (0.0, 1.0) for k in range(8)},
    }


FORWARD_ARC_DEG = 45.0
"""A sonar within this many degrees of the heading looks forward; the others look back."""


@dataclass(frozen=True)
class SonarRoles:
    """Which of a scenario's sonars look ahead, forward or back, for the tilings' resolutions.

    The rule that makes the features work for any number of sonars: a sonar is *forward* when its
    bearing is within ±45° of the heading, else *rear*; the forward sonar nearest the heading
    (the first in the scenario's order on a tie) is the one *ahead*. For the paper's five
    sonars (0°, 30°, −30°, −135°, 135°): ahead is ``sonar_0``, forward are the first three.

    >>> from acquire_pymunk.scenario import SensorSpec
    >>> r = SonarRoles.of(SensorSpec(sonar_bearings_deg=(90.0, 10.0, -5.0, 180.0)))
    >>> r.ahead, r.forward
    ('sonar_-5', ('sonar_10', 'sonar_-5'))
    >>> r.resolutions(ahead=3, forward=2, rear=1)
    (1, 2, 3, 1)
    """

    names: tuple[str, ...]
    """Every sonar's observation name, in the scenario's order."""
    forward: tuple[str, ...]
    """The forward sonars, in the scenario's order."""
    ahead: str | None
    """The forward sonar nearest the heading (None without forward sonars)."""

    @classmethod
    def of(cls, sensors: SensorSpec) -> SonarRoles:
        """The roles of ``sensors``' sonars."""
        bearings = sensors.sonar_bearings_deg
        names = sensors.sonar_names
        forward = [i for i, b in enumerate(bearings) if abs(b) <= FORWARD_ARC_DEG]
        ahead = min(forward, key=lambda i: abs(bearings[i])) if forward else None
        return cls(names, tuple(names[i] for i in forward), None if ahead is None else names[ahead])

    def resolutions(
        self, *, ahead: int, forward: int, rear: int, only: tuple[str, ...] | None = None
    ) -> tuple[int, ...]:
        """Per sonar (of ``only``, default all): ``ahead``, ``forward`` or ``rear`` tiles."""
        return tuple(
            ahead if n == self.ahead else forward if n in self.forward else rear
            for n in (self.names if only is None else only)
        )


def paper_features(
    sensors: SensorSpec, n_rooms: int, sonar_cap: float = 10.0, *, see_door: bool = True
) -> FeatureSpec:
    """The paper's Table 2: 10 tilings, memories 172,800, 180,000 and 8 × 81,000.

    With ``see_door=False`` the first tiling leaves out door distance and bearing (it is then
    called ``room``): a learner that must find the doorway from its sonars (``MAIN_FEATURES``).

    The paper gives no resolutions or ranges; these were chosen by measurement (``docs/design.md``, "Tile coding").
    Sonars are clipped at ``sonar_cap`` feet (a wall farther than that does not matter for the next
    few steps). Resolutions are coarse: every tiling carries 7–10 variables, and finer tiles (3–5
    per sonar) made one-step-apart states share only ~4.5 of 10 tiles, so that nothing learnt in one
    state carried to the next and a primitive learner barely beat a random policy. The food tilings
    keep only what steering to the food needs: the slice's activation (4 tiles), speed (2), turn rate
    (3) and whether a wall is close ahead (the sonar ahead, 2); the other sonars get a single tile.
    Which sonar gets how many tiles follows :class:`SonarRoles`, so any sonars work.
    """
    roles = SonarRoles.of(sensors)
    sonars_all = roles.names
    ranges = _ranges(sonars_all, sonar_cap)
    discrete = {"room": n_rooms, "food_eaten_in_room": 2}
    where = ("door_distance", "door_bearing") if see_door else ()
    door = TilingSpec(
        "door" if see_door else "room",
        ("room", *where, *roles.forward, "speed", "angular_velocity", "food_eaten_in_room"),
        (1, *(4, 8)[: len(where)],
         *roles.resolutions(ahead=3, forward=2, rear=1, only=roles.forward), 2, 3, 1),
        memory=172_800,
    )  # fmt: skip
    sonars = TilingSpec(
        "sonars",
        (*sonars_all, "room", "speed", "angular_velocity", "food_eaten_in_room"),
        (*roles.resolutions(ahead=3, forward=2, rear=1), 1, 2, 3, 1),
        memory=180_000,
    )
    food = tuple(
        TilingSpec(
            f"food_slice_{k}",
            (f"food_slice_{k}", "speed", "angular_velocity", *sonars_all),
            (4, 2, 3, *roles.resolutions(ahead=2, forward=1, rear=1)),
            memory=81_000,
        )
        for k in range(8)
    )
    return FeatureSpec((door, sonars, *food), ranges, discrete)


MainFeatures = Literal["paper", "doorless"]
"""The main tile codings (``LearningConfig.main_features``)."""


MAIN_FEATURES: tuple[str, ...] = get_args(MainFeatures)
"""Their names: ``paper`` (Table 2, which sees the door) and ``doorless`` (door distance and
bearing left out of the main values; the macros' own values and the subgoal tests still see
them)."""


def main_features(
    kind: MainFeatures, sensors: SensorSpec, n_rooms: int, sonar_cap: float = 10.0
) -> FeatureSpec:
    """The main tile coding called ``kind`` (:data:`MAIN_FEATURES`)."""
    if kind not in MAIN_FEATURES:
        raise ConfigError("main_features", kind, f"must be one of {list(MAIN_FEATURES)}")
    return paper_features(sensors, n_rooms, sonar_cap, see_door=kind != "doorless")


MacroFeatures = Literal["split", "joint", "sides", "sides_shared"]
"""The macros' own tile codings (``LearningConfig.macro_features``)."""


MACRO_FEATURES: tuple[str, ...] = get_args(MacroFeatures)
"""Their names: ``split`` (a door tiling and a sonar tiling, summed), ``joint`` (one tiling
over the door's distance and bearing, speed, turn rate and the sonar ahead), ``sides`` (the
``joint`` tiling, and the same tiling of each side's doorway, for robots with
``SensorSpec.door_sides``: a macro whose subgoal is on one of those distances reads only its
tiling) and ``sides_shared`` (the same tilings without the room: a macro whose subgoal holds in
every room, such as "the doorway on this side", learns one policy from all of them)."""


def _side_features(
    door_vars: tuple[str, ...],
    door_res: tuple[int, ...],
    ahead: tuple[str, ...],
    ranges: dict,
    n_rooms: int,
) -> FeatureSpec:
    """The ``joint`` tiling of the nearest doorway and the same tiling of each side's, over
    ``door_vars`` (with or without the room), each macro reading only the one over its entry."""
    resolutions = (*door_res, *(3,) * len(ahead))
    joint = TilingSpec("door", (*door_vars, *ahead), resolutions, 20_000)
    own = door_vars[: door_vars.index("door_distance")]  # ("room",) or ()
    tilings = (joint, *(
        TilingSpec(f"door_{side}", (*own, *SIDE_NAMES[2 * k : 2 * k + 2], *door_vars[-2:], *ahead),
                   resolutions, 20_000)
        for k, side in enumerate(DOOR_SIDES)
    ))  # fmt: skip
    ranges = ranges | {n: (0.0, 10.0) for n in SIDE_NAMES[::2]}
    ranges |= {n: (-math.pi, math.pi) for n in SIDE_NAMES[1::2]}
    return FeatureSpec(tilings, ranges, {"room": n_rooms}, by_entry=True)


def macro_features(
    sensors: SensorSpec,
    n_rooms: int,
    sonar_cap: float = 10.0,
    kind: MacroFeatures = "split",
) -> FeatureSpec:
    """The smaller tile coding of a macro's own action values: where the door is, and the walls.

    Coarse for the same reason as :func:`paper_features`: with 8 × 12 door tiles and 4 tiles per
    sonar, the hand-coded doorway macros reached their subgoal in 14% of their runs after 300k
    steps; with these, 30%. ``split`` sums two tilings: the door's (room, distance 5, bearing 8,
    speed 2, turn rate 3) and the sonars' (forward sonars 2 tiles, rear ones 1, speed, turn
    rate). ``joint`` (the default) is one tiling over the door's variables and the sonar ahead
    (3 tiles; none if no sonar looks ahead): a second tiling adds, in every state, per-action
    terms learnt from everywhere else, and with it the greedy policies learnt after 100k steps
    reached the doorway from 18 % of random starts, against 57 % with the one tiling
    (docs/results/macro-levers.md).
    """
    if kind not in MACRO_FEATURES:
        raise ConfigError("macro_features", kind, f"must be one of {list(MACRO_FEATURES)}")
    if kind in ("sides", "sides_shared") and not sensors.door_sides:
        raise needs_side_sensors("macro_features", kind)
    roles = SonarRoles.of(sensors)
    ranges = _ranges(roles.names, sonar_cap)
    door_vars = ("room", "door_distance", "door_bearing", "speed", "angular_velocity")
    door_res = (1, 5, 8, 2, 3)
    ahead = () if roles.ahead is None else (roles.ahead,)
    skip = 1 if kind == "sides_shared" else 0  # one policy for every room: no room, first
    if kind == "joint":
        tilings = (
            TilingSpec("door", (*door_vars[skip:], *ahead),
                       (*door_res[skip:], *(3,) * len(ahead)), 20_000),
        )  # fmt: skip
    elif kind in ("sides", "sides_shared"):
        return _side_features(door_vars[skip:], door_res[skip:], ahead, ranges, n_rooms)
    else:
        tilings = (
            TilingSpec("door", door_vars, door_res, memory=20_000),
            TilingSpec(
                "sonars",
                (*roles.names, "speed", "angular_velocity"),
                (*roles.resolutions(ahead=2, forward=2, rear=1), 2, 3),
                30_000,
            ),
        )
    return FeatureSpec(tilings, ranges, {"room": n_rooms})
