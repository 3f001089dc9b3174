"""Agents for the continuing foraging task, behind one interface (``seed``, ``start``, ``step``).

- :class:`MacroQAgent`: Macro Q-learning (McGovern, Sutton & Fagg 1997; the paper's eq. 1) over the
  paper's tile coding, with a given set of macros;
- :class:`PrimitiveQAgent`: the same learner with primitives only (the paper's baseline);
- :class:`DoorwayMacroAgent`: with one hand-coded "go to the doorway" macro per room;
- :class:`ScriptedForager`: a hand-written controller with no learning (the ceiling on plots).

One step of :class:`MacroQAgent`, on arriving in ``s'`` with reward ``r`` after primitive ``a`` in
``s`` (all targets use the weights as they were before this step's updates):

1. the primitive: ``Q(s, a) += α/n [r + γ max_b Q(s', b) − Q(s, a)]``, the max over primitives and
   the macros available in ``s'`` (also while a macro runs);
2. every macro's own values, off-policy: ``Q_m(s, a) += α_m/n_m [ρ_m + γ (1 − ρ_m) max_c Q_m(s', c)
   − Q_m(s, a)]`` with ``ρ_m = 1`` if ``s'`` is in ``m``'s subgoal;
3. if the running macro ``m`` (started in ``s_t``, now ``n`` steps old) reached its subgoal or timed
   out: ``Q(s_t, m) += α/n [Σ γ^i r_{t+1+i} + γ^n max_b Q(s', b) − Q(s_t, m)]``;
4. the next action: the running macro's greedy primitive, or ε-greedy over primitives and available
   macros (ties broken at random); a chosen macro starts in ``s'``.

The four steps are one compiled function, ``_kernels.agent_step`` (its choice,
``_kernels._choose_action``, also makes the first choice and the ones ``agent_act`` makes outside
a step); the agent classes hold the state, the macros' subgoals and their records.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Literal, Protocol, runtime_checkable

import numpy as np

from acquire_pymunk.dynamics import DynamicsParams
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning import _kernels as K
from acquire_pymunk.learning.options import (
    DOORWAY_INITIATIONS,
    DoorwayInitiation,
    DoorwaySubgoal,
    MacroBank,
    MacroRecord,
    Subgoal,
)
from acquire_pymunk.learning.rng import RandomStream
from acquire_pymunk.learning.tiles import (
    MACRO_FEATURES,
    MAIN_FEATURES,
    FeatureSpec,
    MacroFeatures,
    MainFeatures,
    SonarRoles,
    TileCoder,
    macro_features,
    main_features,
)
from acquire_pymunk.learning.values import ActionValues
from acquire_pymunk.scenario import Scenario

__all__ = [
    "MAX_MACRO_TIMEOUT",
    "Agent",
    "DoorwayMacroAgent",
    "LearningConfig",
    "MacroQAgent",
    "PrimitiveQAgent",
    "ScriptedForager",
    "doorway_subgoals",
]


MAX_MACRO_TIMEOUT = 1_000_000
"""Most primitive steps a macro may run (the step counters are 64-bit integers in kernels)."""
MAX_MACRO_REPLAY = 16
"""At most this many replayed transitions per step (``LearningConfig.macro_replay``): the
random stream keeps enough draws buffered for one step (``rng.MARGIN``)."""


_MACRO_VALUES = {"smdp": K.MV_SMDP, "intra_option": K.MV_INTRA, "both": K.MV_BOTH}
_INTRA_WEIGHTS = {"greedy": K.IW_GREEDY, "probability": K.IW_PROBABILITY}
_MACRO_POLICIES = {"learned": K.MP_LEARNED, "door_controller": K.MP_DOOR_CONTROLLER}
MacroPolicy = Literal["learned", "door_controller"]
TURN_GAIN = 0.5
"""The door controller's desired angular velocity per radian of bearing error (1/step)."""
CRUISE_SPEED = 0.45
"""The door controller's speed when its target is straight ahead (ft/step)."""
_CONTROLLER_DYNAMICS = DynamicsParams()
"""The dynamics the door controller (``_kernels.steer``) is written for: the paper's."""


@dataclass(frozen=True)
class LearningConfig:
    """Parameters of Macro Q-learning (SPEC §6 defaults; the macro levers of issue 12 default to
    the improved configuration, and ``LearningConfig(**PAPER_LEARNING)`` is the paper's)."""

    alpha: float = 0.05
    """Effective step size of the main values, split over the active tilings (α/n per weight)."""
    gamma: float = 0.99
    """Discount per primitive step."""
    epsilon: float = 0.1
    """Probability of a uniformly random choice among primitives and available macros."""
    initial_value: float = 1.0
    """Q(s, a) before learning, for primitives and for new macros' main values. The paper starts
    at 0, but then a tile-coded learner stalls (one action's first positive value generalises
    everywhere and it is repeated forever: 2 food in 200k steps); 1.0 is optimistic early on (an
    untried action looks better than a tried one) yet below the value of a good policy (≈ 3)."""
    macro_alpha: float = 0.2
    """Effective step size of the macros' own values (the paper gives none; 0.2 learnt the doorway
    macros' policies fastest of 0.05 and 0.2)."""
    macro_timeout: int = 100
    """A running macro ends after this many primitive steps."""
    macro_gamma: float = 0.99
    """Discount per step of the macros' own values, in their pseudo-reward task (the paper has
    one discount, γ = 0.99, for both). A smaller one widens the gap between a step towards the
    subgoal and a step away, but 0.95 made the doorway macros' policies worse (README)."""
    macro_off_policy: bool = True
    """Every macro learns from every primitive transition (else only the running one)."""
    doorway_radius: float = 1.5
    """Feet from a doorway's centre that count as "at the doorway" for the hand-coded macros
    (half the paper's 3 ft opening)."""
    doorway_initiation: DoorwayInitiation = "room"
    """Where a hand-coded doorway macro of room r may start: inside r (the earlier macro work's
    "go to the doorway"), or outside r (``outside``: "enter room r", ending at its doorway)."""
    exploration: Literal["all", "primitives"] = "all"
    """What an ε-random choice picks from: primitives and available macros alike (``all``, the
    paper's), or the primitives only (``primitives``; the greedy choice still sees the macros)."""
    interruption: bool = False
    """End a running macro early where another choice's main value beats its own by more than
    ``interruption_margin`` (Sutton, Singh, Precup & Ravindran 1998); its SMDP update (if any)
    then bootstraps from there, as at a timeout. The paper: off; the default: off since round 10
    (on in rounds 2–9: with learnt policies on the joint tiling, macros run to their end do
    better, README round 8)."""
    interruption_margin: float = 0.05
    """How much better another choice must be to interrupt (value units, ≥ 0)."""
    macro_values: Literal["smdp", "intra_option", "both"] = "intra_option"
    """How the macros' main values ``Q(s, m)`` learn: from each finished run of the macro
    (``smdp``, the paper's eq. 1), on every step whose primitive the macro's own greedy policy
    would have taken (``intra_option``, Sutton, Precup & Singh 1998), or both."""
    intra_option_weight: Literal["greedy", "probability"] = "greedy"
    """How much an intra-option update of ``Q(s, m)`` counts on a step whose action ``a`` is one
    of the macro's greedy choices: fully (``greedy``), or by the probability that the macro's
    policy, breaking ties at random, takes ``a`` (``probability``: ``1/k`` for ``k`` tied best
    actions; an untrained macro's 13 equal values then count 1/13, not 1, per step)."""
    new_macro_value: Literal["initial", "zero"] = "initial"
    """A new macro's main values start at ``initial_value`` like the primitives' (SPEC §6) or
    at zero (below every primitive: it is chosen greedily only once it has earned it)."""
    main_features: MainFeatures = "paper"
    """The main values' tile coding (``tiles.MAIN_FEATURES``): the paper's Table 2, or
    ``doorless``, without door distance and bearing (a world in which the learner must find the
    doorway from its sonars; the macros' own values still see the door)."""
    macro_features: MacroFeatures = "joint"
    """The macros' own tile coding (``tiles.MACRO_FEATURES``): a door tiling and a sonar tiling,
    summed (``split``, the paper's reading), or one tiling over the door's distance and bearing,
    speed, turn rate and the sonar ahead (``joint``, the default since round 10), whose learnt
    policies reach their subgoal sooner (round 8)."""
    macro_tilings: int = 1
    """How many displaced copies of each of the macros' own two tilings (``tiles.macro_features``):
    1, the default, is the coarse coding above; more keep its breadth and draw finer lines, so
    that a macro's policy can tell, say, "facing the door" from "nearly facing it"."""
    macro_shaping: float = 0.0
    """κ, per foot: the macros' own pseudo-reward gains potential-based shaping (Ng, Harada &
    Russell 1999) ``γ_m Φ(s') − Φ(s)`` with ``Φ = −κ d``, ``d`` the distance (in the band's own
    entry, e.g. feet of door distance) from the macro's band subgoal, or the world's diagonal
    outside the band's room. It leaves each macro's optimal policy unchanged and tells an
    untrained one which way the subgoal lies. 0 (the paper's): no shaping. Cluster subgoals
    have no such distance and are never shaped."""
    macro_action_gap: float = 0.0
    """β ∈ [0, 1): the macros' own values learn by advantage learning (Baird 1999; Bellemare,
    Ostrovski, Guez, Thomas & Munos 2016): each target loses ``β (max_c Q_m(s, c) − Q_m(s, a))``.
    One step's acceleration changes little, so the true values of a macro's 13 actions differ by
    far less than its coarse tiles' errors; the operator widens the gap between the greedy action
    and the rest and keeps the greedy policy of the optimal values. 0 (the paper's): Q-learning.
    β = 0.5 did not make the learnt policies better (README, round 8)."""
    macro_replay: int = 4
    """Experience replay of the macros' own values (Lin 1992): every step, this many stored
    transitions, drawn uniformly from the last ``macro_replay_memory``, get the macros' one-step
    update again, each with its subgoal tests redone in its ``s'`` (so a macro created later
    learns from them too). 0 (the paper's): none; 4, the default since round 10. Not with
    ``macro_shaping``."""
    macro_replay_memory: int = 10_000
    """How many of the latest transitions the replay draws from (steps)."""
    macro_replay_warm_start: bool = False
    """With replay: the memory fills from the first step, before any macro exists, and each new
    macro learns from the whole memory once, oldest first, when it is created (a macro that
    discovery creates late starts from the behaviour seen so far). Off: the memory fills only
    while some macro exists, and a new macro learns from it only by the draws that follow."""
    macro_policy: MacroPolicy = "learned"
    """What a running macro does: follow its own learnt values (``learned``, the paper's), or
    a fixed door controller (``door_controller``: the scripted forager's steering towards
    ``door_bearing``, for every macro of the agent). The second gives the hand-coded doorway
    macros closed-loop policies that work from the first step, as McGovern & Sutton's (1998)
    macros were; for discovered macros it is a diagnostic (a policy that reaches an approach
    subgoal, whatever the macro has learnt). Intra-option learning then credits a macro on the
    steps where the controller's action was taken."""

    def __post_init__(self) -> None:
        checks = {
            "alpha": (0.0, 1.0, False),
            "gamma": (0.0, 1.0, True),
            "macro_gamma": (0.0, 1.0, True),
            "epsilon": (0.0, 1.0, True),
            "macro_alpha": (0.0, 1.0, False),
        }
        for name, (lo, hi, lo_ok) in checks.items():
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ConfigError(name, v, "must be a finite number")
            if not ((lo <= v if lo_ok else lo < v) and v <= hi):
                raise ConfigError(name, v, f"must lie in {'[' if lo_ok else '('}{lo}, {hi}]")
        v = self.initial_value
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ConfigError("initial_value", v, "must be a finite number")
        t = self.macro_timeout
        if isinstance(t, bool) or not isinstance(t, int) or not 1 <= t <= MAX_MACRO_TIMEOUT:
            raise ConfigError(
                "macro_timeout", t, f"must be an integer in [1, {MAX_MACRO_TIMEOUT:,}]"
            )
        if not isinstance(self.macro_off_policy, bool):
            raise ConfigError("macro_off_policy", self.macro_off_policy, "must be true or false")
        r = self.doorway_radius
        if isinstance(r, bool) or not isinstance(r, int | float) or not 0 < r < math.inf:
            raise ConfigError("doorway_radius", r, "must be a positive finite number")
        if self.doorway_initiation not in DOORWAY_INITIATIONS:
            raise ConfigError(
                "doorway_initiation",
                self.doorway_initiation,
                f"must be one of {list(DOORWAY_INITIATIONS)}",
            )
        if self.exploration not in ("all", "primitives"):
            raise ConfigError("exploration", self.exploration, "must be 'all' or 'primitives'")
        if not isinstance(self.interruption, bool):
            raise ConfigError("interruption", self.interruption, "must be true or false")
        if self.macro_values not in _MACRO_VALUES:
            raise ConfigError(
                "macro_values", self.macro_values, f"must be one of {list(_MACRO_VALUES)}"
            )
        if self.intra_option_weight not in _INTRA_WEIGHTS:
            raise ConfigError(
                "intra_option_weight",
                self.intra_option_weight,
                f"must be one of {list(_INTRA_WEIGHTS)}",
            )
        if self.new_macro_value not in ("initial", "zero"):
            raise ConfigError(
                "new_macro_value", self.new_macro_value, "must be 'initial' or 'zero'"
            )
        if self.macro_policy not in _MACRO_POLICIES:
            raise ConfigError(
                "macro_policy", self.macro_policy, f"must be one of {list(_MACRO_POLICIES)}"
            )
        if self.main_features not in MAIN_FEATURES:
            raise ConfigError(
                "main_features", self.main_features, f"must be one of {list(MAIN_FEATURES)}"
            )
        if self.macro_features not in MACRO_FEATURES:
            raise ConfigError(
                "macro_features", self.macro_features, f"must be one of {list(MACRO_FEATURES)}"
            )
        c = self.macro_tilings
        if isinstance(c, bool) or not isinstance(c, int) or not 1 <= c <= 16:
            raise ConfigError("macro_tilings", c, "must be an integer in [1, 16]")
        k = self.macro_shaping
        if isinstance(k, bool) or not isinstance(k, int | float) or not 0 <= k < math.inf:
            raise ConfigError("macro_shaping", k, "must be a finite number >= 0")
        b = self.macro_action_gap
        if isinstance(b, bool) or not isinstance(b, int | float) or not 0 <= b < 1:
            raise ConfigError("macro_action_gap", b, "must be a number in [0, 1)")
        n = self.macro_replay
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= MAX_MACRO_REPLAY:
            raise ConfigError("macro_replay", n, f"must be an integer in [0, {MAX_MACRO_REPLAY}]")
        n = self.macro_replay_memory
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 10_000_000:
            raise ConfigError("macro_replay_memory", n, "must be an integer in [1, 10,000,000]")
        if not isinstance(self.macro_replay_warm_start, bool):
            raise ConfigError(
                "macro_replay_warm_start", self.macro_replay_warm_start, "must be true or false"
            )
        if self.macro_replay_warm_start and not self.macro_replay:
            raise ConfigError(
                "macro_replay_warm_start", True, "needs macro_replay > 0 (a replay memory)"
            )
        if self.macro_replay and self.macro_shaping:
            raise ConfigError(
                "macro_replay", self.macro_replay, "cannot be combined with macro_shaping"
            )
        g = self.interruption_margin
        if isinstance(g, bool) or not isinstance(g, int | float) or not 0 <= g < math.inf:
            raise ConfigError("interruption_margin", g, "must be a finite number >= 0")


@runtime_checkable
class Agent(Protocol):
    """The continuing-task interface every agent implements."""

    macros: list[MacroRecord]
    """Records of the agent's macros (empty for agents without)."""
    running_macro: int
    """Index of the macro that chose the last action, or -1."""

    def seed(self, seed: np.random.SeedSequence) -> None:
        """Reset the agent's random generator."""
        ...

    def start(self, obs: np.ndarray) -> int:
        """First action, from the first observation."""
        ...

    def step(self, reward: float, obs: np.ndarray) -> int:
        """Learn from the reward and new observation; return the next primitive action."""
        ...


def doorway_subgoals(
    scenario: Scenario,
    names: tuple[str, ...],
    radius: float,
    initiation: DoorwayInitiation = "room",
) -> list[Subgoal]:
    """One "reach the doorway of this room" subgoal per room (the hand-coded macros), started
    in the room or (``outside``) from the other rooms."""
    return [
        DoorwaySubgoal(
            room=r,
            radius=radius,
            room_index=names.index("room"),
            door_distance_index=names.index("door_distance"),
            name=f"doorway-{room.name}",
            initiation=initiation,
        )
        for r, room in enumerate(scenario.rooms)
    ]


class _Slot:
    """An attribute held in one of the agent's state arrays, which the fused kernel shares."""

    def __init__(self, array: str, index: int, kind: type, doc: str) -> None:
        self.array, self.index, self.kind, self.__doc__ = array, index, kind, doc

    def __get__(self, obj: object, owner: type | None = None):
        if obj is None:
            return self
        return self.kind(getattr(obj, self.array)[self.index])

    def __set__(self, obj: object, value: float) -> None:
        getattr(obj, self.array)[self.index] = value


class MacroQAgent:
    """Macro Q-learning over tile-coded features with a set of macros (see the module docstring).

    Args:
        scenario: the world (for the default feature sets).
        names: the observation's entry names.
        n_primitives: number of primitive actions.
        config: learning parameters.
        subgoals: the macros to start with.
        features: the main tile coding (default: the paper's Table 2).
        macro_features_spec: the macros' own tile coding (default: :func:`macro_features`).
        seed: seeds the agent's generator (ε-greedy draws and tie-breaking).
        macro_capacity: macros to reserve memory for (default: as many as ``subgoals``).
    """

    def __init__(
        self,
        scenario: Scenario,
        names: tuple[str, ...],
        n_primitives: int,
        config: LearningConfig | None = None,
        subgoals: list[Subgoal] | tuple[Subgoal, ...] = (),
        features: FeatureSpec | None = None,
        macro_features_spec: FeatureSpec | None = None,
        seed: int | np.random.SeedSequence = 0,
        macro_capacity: int | None = None,
    ) -> None:
        self.config = config or LearningConfig()
        self.names = tuple(names)
        capacity = len(subgoals) if macro_capacity is None else macro_capacity
        self.n_primitives = n_primitives
        self.coder = TileCoder(
            self.names,
            features
            or main_features(self.config.main_features, scenario.sensors, scenario.n_rooms),
        )
        self.macro_coder = TileCoder(
            self.names,
            macro_features_spec
            or macro_features(
                scenario.sensors,
                scenario.n_rooms,
                copies=self.config.macro_tilings,
                kind=self.config.macro_features,
            ),
        )
        self.q = ActionValues(
            self.coder.size,
            n_primitives,
            self.coder.n_active,
            self.config.initial_value,
            capacity=n_primitives + capacity,
        )
        self.bank = MacroBank(
            self.macro_coder.size, n_primitives, self.macro_coder.n_active, capacity
        )
        cfg = self.config
        # the agent's configuration and scalar state, in the arrays the compiled step reads
        # (_kernels.Settings, and the I_*/F_* slots of the state)
        self._settings = K.Settings(
            np.zeros(K.N_CONFIG_INT, dtype=np.int64), np.zeros(K.N_CONFIG_FLOAT)
        )
        ki, kf = self._settings
        ki[K.C_NP] = n_primitives
        ki[K.C_TIMEOUT] = cfg.macro_timeout
        ki[K.C_OFF_POLICY] = cfg.macro_off_policy
        ki[K.C_EXPLORE] = K.EXPLORE_PRIMITIVES if cfg.exploration == "primitives" else K.EXPLORE_ALL
        ki[K.C_INTERRUPT] = cfg.interruption
        ki[K.C_MACRO_VALUES] = _MACRO_VALUES[cfg.macro_values]
        ki[K.C_INTRA_WEIGHT] = _INTRA_WEIGHTS[cfg.intra_option_weight]
        kf[K.G_STEP] = cfg.alpha / self.coder.n_active
        kf[K.G_MACRO_STEP] = cfg.macro_alpha / self.macro_coder.n_active
        kf[K.G_GAMMA] = cfg.gamma
        kf[K.G_EPSILON] = cfg.epsilon
        kf[K.G_MARGIN] = cfg.interruption_margin
        kf[K.G_MACRO_GAMMA] = cfg.macro_gamma
        ki[K.C_MACRO_POLICY] = _MACRO_POLICIES[cfg.macro_policy]
        kf[K.G_SHAPING] = cfg.macro_shaping
        kf[K.G_SHAPING_FAR] = scenario.diagonal
        kf[K.G_ACTION_GAP] = cfg.macro_action_gap
        ki[K.C_REPLAY] = cfg.macro_replay
        ki[K.C_REPLAY_WARM] = cfg.macro_replay_warm_start
        if cfg.macro_policy == "door_controller":
            if scenario.dynamics != _CONTROLLER_DYNAMICS:
                # its action table and speed forecast are the paper's (K.STEER_*)
                raise ConfigError(
                    "macro_policy",
                    cfg.macro_policy,
                    "the door controller needs the paper's dynamics (friction 0.1, "
                    "accelerations ±0.05, ±0.1, ±0.15); this world's differ",
                )
            n = self.names
            ahead = SonarRoles.of(scenario.sensors).ahead  # as the scripted agent kind's
            ki[K.C_OBS_BEARING] = n.index("door_bearing")
            ki[K.C_OBS_OMEGA] = n.index("angular_velocity")
            ki[K.C_OBS_SPEED] = n.index("speed")
            ki[K.C_OBS_AHEAD] = n.index(ahead) if ahead is not None else -1
            kf[K.G_TURN_GAIN] = TURN_GAIN
            kf[K.G_CRUISE] = CRUISE_SPEED
        self._si = np.zeros(K.N_INT, dtype=np.int64)
        self._sf = np.zeros(K.N_FLOAT)
        self._si[K.I_RUNNING] = -1
        self._si[K.I_FORCE] = -1
        self._si[K.I_NCOL] = n_primitives
        self._si[K.I_CLUSTER] = -1
        self._rng = RandomStream(seed)
        self._phi = np.zeros(self.coder.n_active, dtype=np.int64)
        self._phi_m = np.zeros(self.macro_coder.n_active, dtype=np.int64)
        self._macro_phi = np.zeros(self.coder.n_active, dtype=np.int64)
        self._forced: deque[int] = deque()
        self._fused_args: tuple | None = None
        self._potential = np.zeros((2, max(1, capacity)))
        memory = cfg.macro_replay_memory if cfg.macro_replay else 1
        self._replay = (
            np.zeros((memory, 2, self.macro_coder.n_active), dtype=np.int64),
            np.zeros((memory, len(self.names))),
            np.zeros((memory, 2), dtype=np.int64),
        )
        """The macros' replay memory (``_kernels.replay``), kept across rebinds."""
        for g in subgoals:
            self.add_macro(g)

    # ---- scalar state (views of the state arrays the compiled step shares) ---------------------
    t = _Slot("_si", K.I_T, int, "Steps learnt from.")
    running_macro = _Slot("_si", K.I_RUNNING, int, "Index of the running macro, or -1.")
    _action = _Slot("_si", K.I_ACTION, int, "The last primitive action chosen.")

    @property
    def macros_reached(self) -> np.ndarray:
        """Per macro, whether its subgoal holds in the observation of the last choice, as the
        compiled step found it (a view; for observers, which need not test it again)."""
        if self._fused_args is None:
            self._bind_fused()
        return self._work.status[1, : self.n_macros]

    # ---- macros ------------------------------------------------------------------------------
    @property
    def macros(self) -> list[MacroRecord]:
        """Records of the current macros, in column order."""
        return self.bank.records

    @property
    def n_macros(self) -> int:
        """Number of macros."""
        return len(self.bank)

    def add_macro(self, subgoal: Subgoal) -> int:
        """Add a macro: own values all zero, main values like the primitives' (SPEC §6) or
        zero (``new_macro_value``)."""
        self.q.add_action(0.0 if self.config.new_macro_value == "zero" else None)
        self._si[K.I_NCOL] = self.q.n_actions
        self._fused_args = None
        m = self.bank.add(subgoal, created_at=self.t)
        if self.config.macro_replay_warm_start and self._si[K.I_REPLAY_N]:
            self._bind_fused()
            w = self._work
            K.replay_sweep(
                self.bank._w, m, len(self.bank), self._settings.floats, int(self._si[K.I_REPLAY_N]),
                *self.bank.subgoal_codes, *self._replay, w.replay_status, w.replay_q, w.potential,
            )  # fmt: skip
        return m

    def remove_macro(self, index: int) -> None:
        """Drop a macro and its column of main values (a running one is stopped first)."""
        if self.running_macro == index:
            self.running_macro = -1
        elif self.running_macro > index:
            self.running_macro -= 1
        self.q.remove_action(self.n_primitives + index)
        self.bank.remove(index)
        self._si[K.I_NCOL] = self.q.n_actions
        self._fused_args = None

    # ---- the interface -------------------------------------------------------------------------
    def seed(self, seed: np.random.SeedSequence | int) -> None:
        """Reset the agent's random generator."""
        self._rng = RandomStream(seed)
        self._fused_args = None

    def start(self, obs: np.ndarray) -> int:
        """Choose the first action."""
        self.running_macro = -1
        return self._fused_act(obs, K.ACT_FEATURES | K.ACT_VALUES)

    def step(self, reward: float, obs: np.ndarray) -> int:
        """Learn from ``(s, a, r, s')`` and return the next primitive action."""
        return self._fused_step(reward, obs, K.MODE_ACT)

    def force_choices(self, columns: Iterable[int]) -> None:
        """Script the next ε-greedy choices: each of ``columns`` (a primitive, or
        ``n_primitives + m`` to start macro ``m``) replaces one choice, in order, and draws no
        random number. For tests and demonstrations; choices made by a running macro are not
        replaced."""
        self._forced.extend(int(c) for c in columns)

    def _next_forced(self) -> None:
        if self._forced and self._si[K.I_FORCE] < 0:
            self._si[K.I_FORCE] = self._forced.popleft()

    # ---- the fused path ----------------------------------------------------------------------
    def _bind_fused(self) -> tuple:
        """The state records of the compiled step (``_kernels.Settings``, ``Values``, ``Coding``,
        ``Workspace``, ``Subgoals``, ``Clusters``), in ``agent_step``'s order: the one place
        they are assembled, rebuilt whenever an array in them was reallocated (new columns,
        more macros or clusters), which is what ``_fused_args = None`` asks for. The compiled
        step gets their arrays one by one (``_kernels.flat_records``: numba dispatches arrays
        faster than tuples)."""
        cap = max(1, self.bank._w.shape[0])
        cols = self.q._w.shape[1]
        work = K.Workspace(
            phi=self._phi, phi_m=self._phi_m, macro_phi=self._macro_phi,
            phi2=np.zeros_like(self._phi), phi2_m=np.zeros_like(self._phi_m),
            q2=np.zeros(cols), qm2=np.zeros((cap, self.n_primitives)),
            status=np.zeros((3, cap), dtype=np.bool_),
            options=np.zeros(cols, dtype=np.int64),
            ties=np.zeros(max(cols, self.n_primitives), dtype=np.int64), choice=np.zeros(cols),
            potential=self._potential_for(cap), replay_idx=self._replay[0],
            replay_obs=self._replay[1], replay_meta=self._replay[2],
            replay_status=np.zeros((2, cap), dtype=np.bool_),
            replay_q=np.zeros((cap, self.n_primitives)),
        )  # fmt: skip
        self._work = work
        self._fused_args = K.flat_records(
            self._settings, self._si, self._sf, self._rng.raw, self._rng.state,
            K.Values(self.q._w, self.q.touched, self.q.column_init, self.bank._w),
            self.coder.packed(), self.macro_coder.packed(), work,
            K.Subgoals(*self.bank.subgoal_codes), self._clusters(),
        )  # fmt: skip
        return self._fused_args

    def _potential_for(self, cap: int) -> np.ndarray:
        """The macros' shaping potentials, kept across rebinds (the step carries Φ(s) over);
        a larger bank gets a larger array, which the choice that follows fills."""
        if self._potential.shape[1] < cap:
            self._potential = np.zeros((2, cap))
        return self._potential

    def _clusters(self) -> K.Clusters:
        """The clustering record of the compiled step (placeholders: this agent does not
        cluster)."""
        z = np.zeros(1, dtype=np.int64)
        return K.Clusters(
            centres=np.zeros((1, 1)), counts=z, cidx=z, cweight=np.zeros(1), vec=np.zeros(1),
            stats=np.zeros((2, 1), dtype=np.int64), grid_dims=z, head=z,
            links=np.zeros((3, 1), dtype=np.int64), q=np.zeros((2, 1), dtype=np.int64),
        )  # fmt: skip

    def _fused_step(self, reward: float, obs: np.ndarray, mode: int) -> int:
        """One step of ``_kernels.agent_step``, then the records its events call for."""
        args = self._fused_args or self._bind_fused()
        self._rng.reserve()
        self._next_forced()
        action = K.step_flat(obs, float(reward), mode, *args)
        si = self._si
        if si[K.I_END] >= 0:
            m, done = int(si[K.I_END]), bool(si[K.I_REACHED])
            self.bank.records[m].successes += done
            self._on_macro_end(m, done)
        if si[K.I_START] >= 0:
            self.bank.records[int(si[K.I_START])].executions += 1
        return action

    def _fused_act(self, obs: np.ndarray, mode: int) -> int:
        """A choice outside a learning step (``_kernels.agent_act``), then its record."""
        args = self._fused_args or self._bind_fused()
        self._rng.reserve()
        self._next_forced()
        action = K.act_flat(obs, mode, *args)
        if self._si[K.I_START] >= 0:
            self.bank.records[int(self._si[K.I_START])].executions += 1
        return action

    def _on_macro_end(self, m: int, reached: bool) -> None:
        """Called when macro ``m`` ends (a hook for agents that judge their macros)."""


class PrimitiveQAgent(MacroQAgent):
    """Q-learning over the same features with primitive actions only (the paper's baseline)."""

    def __init__(
        self,
        scenario: Scenario,
        names: tuple[str, ...],
        n_primitives: int,
        config: LearningConfig | None = None,
        features: FeatureSpec | None = None,
        seed: int | np.random.SeedSequence = 0,
    ) -> None:
        super().__init__(scenario, names, n_primitives, config, (), features, None, seed)


class DoorwayMacroAgent(MacroQAgent):
    """Macro Q-learning with one hand-coded doorway macro per room (the earlier macro work)."""

    def __init__(
        self,
        scenario: Scenario,
        names: tuple[str, ...],
        n_primitives: int,
        config: LearningConfig | None = None,
        features: FeatureSpec | None = None,
        macro_features_spec: FeatureSpec | None = None,
        seed: int | np.random.SeedSequence = 0,
    ) -> None:
        config = config or LearningConfig()
        subgoals = doorway_subgoals(
            scenario, tuple(names), config.doorway_radius, config.doorway_initiation
        )
        super().__init__(
            scenario, names, n_primitives, config, subgoals, features, macro_features_spec, seed
        )


@dataclass
class ScriptedForager:
    """Steer to the food when it is in the robot's room, else to the nearest doorway; no learning.

    A proportional controller on the bearing: it turns until the target is ahead, then accelerates
    to a cruising speed that drops when the target is off to the side or a wall is close ahead.

    Args:
        names: the observation's entry names.
        turn_gain: desired angular velocity per radian of bearing error.
        cruise_speed: speed when the target is straight ahead, ft/step.
        ahead_sonar: the sonar that says a wall is close ahead (default ``sonar_0`` where the
            robot has one; with none, the controller does not slow down for walls).
    """

    names: tuple[str, ...]
    turn_gain: float = TURN_GAIN
    cruise_speed: float = CRUISE_SPEED
    ahead_sonar: str | None = None
    macros: list[MacroRecord] = field(default_factory=list)
    running_macro: int = -1

    def __post_init__(self) -> None:
        n = self.names
        self._i = {k: n.index(k) for k in (
            "food_visible", "food_bearing", "door_bearing", "door_distance", "speed",
            "angular_velocity", "food_distance", "food_eaten_in_room",
        )}  # fmt: skip
        ahead = self.ahead_sonar or ("sonar_0" if "sonar_0" in n else None)
        self._ahead = n.index(ahead) if ahead is not None else -1

    def seed(self, seed: np.random.SeedSequence | int) -> None:
        """Nothing to seed: the controller is deterministic."""

    def start(self, obs: np.ndarray) -> int:
        """First action."""
        return self._act(obs)

    def step(self, reward: float, obs: np.ndarray) -> int:
        """Next action (no learning)."""
        return self._act(obs)

    def _act(self, obs: np.ndarray) -> int:
        i = self._i
        if obs[i["food_visible"]] > 0.5 and obs[i["food_eaten_in_room"]] < 0.5:
            bearing = obs[i["food_bearing"]]
        else:  # the food is in another room (maybe visible through the wall): the doorway first
            bearing = obs[i["door_bearing"]]
        ahead = float(obs[self._ahead]) if self._ahead >= 0 else -1.0
        return int(K.steer(float(bearing), float(obs[i["angular_velocity"]]),
                           float(obs[i["speed"]]), ahead, self.turn_gain, self.cruise_speed))  # fmt: skip
