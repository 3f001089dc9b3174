"""``LearningConfig``: the parameters of Macro Q-learning, with their units and their checks.

The defaults are the configuration measured best (``docs/results/``); the paper's configuration
of the macros is :data:`PAPER_LEARNING` (what the ``acquire-paper`` and ``doorway-paper`` kinds
run). ``docs/design.md`` says why each default is what it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from acquire_pymunk._checks import check_choice, check_flag, check_integer, check_number
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.features import MacroFeatures, MainFeatures
from acquire_pymunk.learning.kernels.records import Exploration, MacroValues
from acquire_pymunk.learning.subgoals import DoorwayMacros

__all__ = [
    "MAX_MACRO_REPLAY",
    "MAX_MACRO_TIMEOUT",
    "MAX_TRACE_LENGTH",
    "PAPER_LEARNING",
    "TRACE_CUTOFF",
    "LearningConfig",
]

MAX_MACRO_TIMEOUT = 1_000_000
"""Most primitive steps a macro may run (the step counters are 64-bit integers in kernels)."""
MAX_MACRO_REPLAY = 16
"""At most this many replayed transitions per step (``LearningConfig.macro_replay``): the random
stream keeps enough draws buffered for one step (``rng.MARGIN``)."""
MAX_REPLAY_MEMORY = 10_000_000
"""Most transitions the replay memory may hold."""
TRACE_CUTOFF = 1e-3
"""An eligibility trace is dropped once it would fall below this (``trace_length``)."""
MAX_TRACE_LENGTH = 10_000
"""Most steps an eligibility trace may last (each step updates every live one)."""


@dataclass(frozen=True)
class LearningConfig:
    """Parameters of Macro Q-learning: step sizes per active feature, discounts per primitive
    step, values in units of reward (food)."""

    alpha: float = 0.05
    """Effective step size of the main values, split over the active tilings (α/n per weight)."""
    gamma: float = 0.99
    """Discount per primitive step."""
    epsilon: float = 0.1
    """Probability of a uniformly random choice among primitives and available macros (among
    the primitives only with ``exploration = "primitives"``)."""
    initial_value: float = 1.0
    """Q(s, a) before learning, for primitives and new macros' main values. The paper starts
    at 0, but then a tile-coded learner stalls (one action's first positive value generalises
    everywhere and it is repeated forever: 2 food in 200k steps); 1.0 is optimistic early on (an
    untried action looks better than a tried one) yet below the value of a good policy in two_rooms
    (≈ 3). Values scale with the food rate over 1 − γ, so in worlds where food is farther away a
    lower one fits (0.3 in three_rooms and four_rooms, 0.1 in the 3 × 3 grid)."""
    macro_alpha: float = 0.2
    """Effective step size of the macros' own values (the paper gives none; 0.2 learnt the
    doorway macros' policies faster than 0.05)."""
    macro_timeout: int = 100
    """A running macro ends after this many primitive steps."""
    macro_gamma: float = 0.99
    """Discount per step of the macros' own values, in their pseudo-reward task (the paper has
    one discount for both; 0.95 made the doorway macros' policies worse)."""
    doorway_radius: float = 1.5
    """Feet from a doorway's centre that count as "at the doorway" for the hand-coded macros
    (half the paper's 3 ft opening)."""
    doorway_macros: DoorwayMacros = "room"
    """The hand-coded doorway macros: one per room, to its nearest doorway (``room``, the earlier
    macro work's), or one per doorway of each room, by its side (``sides``; a robot with side
    sensors, ``SensorSpec.door_sides``)."""
    interruption: bool = False
    """End a running macro early where another choice's main value beats its own by more than
    ``interruption_margin`` (Sutton, Singh, Precup & Ravindran 1998); its SMDP update (if any)
    then bootstraps from there, as at a timeout. Off in the paper and by default: with learnt
    policies on the joint tiling, macros run to their end do better."""
    interruption_margin: float = 0.05
    """How much better another choice must be to interrupt (value units, ≥ 0)."""
    macro_values: MacroValues = "intra_option"
    """How the macros' main values ``Q(s, m)`` learn: from each finished run of the macro
    (``smdp``, the paper's eq. 1), on every step whose primitive the macro's own greedy policy
    would have taken (``intra_option``, Sutton, Precup & Singh 1998)."""
    main_features: MainFeatures = "paper"
    """The main values' tile coding (``tiles.MAIN_FEATURES``): the paper's Table 2, or
    ``doorless``, without door distance and bearing (a world in which the learner must find the
    doorway from its sonars; the macros' own values still see the door)."""
    macro_features: MacroFeatures = "joint"
    """The macros' own tile coding (``tiles.MACRO_FEATURES``): a door tiling and a sonar tiling,
    summed (``split``, the paper's reading); one tiling over the door's distance and bearing,
    speed, turn rate and the sonar ahead (``joint``), whose learnt policies reach their subgoal
    sooner; ``sides`` and ``sides_shared`` (for robots with side sensors) are its variants with
    each side's doorway, the second without the room (``features.MACRO_FEATURES``)."""
    macro_replay: int = 4
    """Experience replay of the macros' own values (Lin 1992): every step, this many stored
    transitions, drawn uniformly from the last ``macro_replay_memory``, get the macros' one-step
    update again, each with its subgoal tests redone in its ``s'`` (so a macro created later
    learns from them too). 0 (the paper's): none."""
    macro_replay_memory: int = 10_000
    """How many of the latest transitions the replay draws from (steps)."""
    exploration: Exploration = "all"
    """What ε's random choice draws from: every primitive and available macro (``all``, the
    paper's ε-greedy), or the primitives only (``primitives``: a macro starts only as the greedy
    choice, since a random macro commits the robot for up to ``macro_timeout`` steps, a random
    primitive for one)."""
    trace_decay: float = 0.0
    """λ of Watkins's Q(λ) with replacing traces for the primitives' main values
    (``kernels.traces``; with macros, the primitives a running macro takes are traced too, and
    a trace lives while the primitive or the macro chosen is the greedy one). 0 (the default,
    and the paper's): one-step Q-learning."""

    @property
    def trace_length(self) -> int:
        """Steps an eligibility trace lasts: until ``(γλ)^steps`` would fall below
        ``TRACE_CUTOFF`` (1 without traces)."""
        decay = self.gamma * self.trace_decay
        if decay <= 0.0:
            return 1
        return max(1, math.ceil(math.log(TRACE_CUTOFF) / math.log(decay)))

    def __post_init__(self) -> None:
        for name in ("alpha", "macro_alpha"):
            check_number(name, getattr(self, name), 0.0, 1.0, low_open=True)
        for name in ("gamma", "macro_gamma", "epsilon"):
            check_number(name, getattr(self, name), 0.0, 1.0)
        check_number("initial_value", self.initial_value)
        check_number("doorway_radius", self.doorway_radius, 0.0, low_open=True)
        check_number("interruption_margin", self.interruption_margin, 0.0)
        check_integer("macro_timeout", self.macro_timeout, 1, MAX_MACRO_TIMEOUT)
        check_integer("macro_replay", self.macro_replay, 0, MAX_MACRO_REPLAY)
        check_integer("macro_replay_memory", self.macro_replay_memory, 1, MAX_REPLAY_MEMORY)
        check_flag("interruption", self.interruption)
        check_choice("doorway_macros", self.doorway_macros, DoorwayMacros)
        check_choice("macro_values", self.macro_values, MacroValues)
        check_choice("main_features", self.main_features, MainFeatures)
        check_choice("macro_features", self.macro_features, MacroFeatures)
        check_choice("exploration", self.exploration, Exploration)
        check_number("trace_decay", self.trace_decay, 0.0, 1.0, high_open=True)
        if self.trace_length > MAX_TRACE_LENGTH:
            raise ConfigError("trace_decay", self.trace_decay, f"with gamma = {self.gamma} its "
                              f"traces last {self.trace_length:,} steps; at most "
                              f"{MAX_TRACE_LENGTH:,}")  # fmt: skip


PAPER_LEARNING: dict[str, Any] = {
    "macro_values": "smdp",
    "interruption": False,
    "interruption_margin": 0.0,
    "macro_timeout": 100,
    "macro_gamma": 0.99,
    "macro_features": "split",
    "macro_replay": 0,
}
"""The paper's configuration of the macros, where the defaults differ or might: SMDP values only
at a macro's end, no interruption, the two summed macro tilings, no replay."""
