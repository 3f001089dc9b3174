"""Agents for the continuing foraging task, behind one interface (``seed``, ``start``, ``step``).

- :class:`MacroQAgent`: Macro Q-learning (McGovern, Sutton & Fagg 1997; the paper's eq. 1) over the
  paper's tile coding, with a given set of macros;
- :class:`~acquire_pymunk.learning.baselines.PrimitiveQAgent`: the same learner with primitives
  only (the paper's baseline);
- :class:`~acquire_pymunk.learning.baselines.DoorwayMacroAgent`: with one hand-coded "go to the
  doorway" macro per room.

One step of :class:`MacroQAgent`, on arriving in ``s'`` with reward ``r`` after primitive ``a`` in
``s``, is one compiled function, ``kernels.step.agent_step``, whose docstring lists its parts and
their equations; the agent classes hold its state records (``kernels.records``) and the macros'
subgoals.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.config import LearningConfig
from acquire_pymunk.learning.features import macro_features, main_features
from acquire_pymunk.learning.interface import Agent, admissible_bounds, checked_observation
from acquire_pymunk.learning.kernels import records as R
from acquire_pymunk.learning.kernels.boundary import act_flat, flat_records, step_flat
from acquire_pymunk.learning.kernels.loop import run_macro_q_flat
from acquire_pymunk.learning.options import MacroBank, MacroRecord
from acquire_pymunk.learning.rng import RandomStream
from acquire_pymunk.learning.subgoals import Subgoal
from acquire_pymunk.learning.tiles import FeatureSpec, TileCoder
from acquire_pymunk.learning.values import ActionValues
from acquire_pymunk.scenario import Scenario

__all__ = ["Agent", "MacroQAgent", "admissible_bounds", "checked_observation"]


_BAD = R.BAD_OBSERVATION
_F64 = np.dtype(np.float64)
"""The dtype of the observations the compiled step takes (NumPy's float64 is a singleton)."""


class _Slot:
    """An attribute held in one of the agent's state arrays, which the compiled step shares."""

    def __init__(self, index: int, doc: str) -> None:
        self.index, self.__doc__ = index, doc

    def __get__(self, obj: object, owner: type | None = None):
        if obj is None:
            return self
        return int(obj._state.ints[self.index])  # type: ignore[attr-defined]

    def __set__(self, obj: object, value: int) -> None:
        obj._state.ints[self.index] = value  # type: ignore[attr-defined]


class MacroQAgent:
    """Macro Q-learning over tile-coded features with a set of macros (see the module docstring).

    Args:
        scenario: the world (for the default feature sets).
        names: the observation's entry names.
        n_primitives: number of primitive actions.
        config: learning parameters.
        subgoals: the macros to start with.
        features: the main tile coding (default: the paper's Table 2).
        macro_features_spec: the macros' own tile coding (default: ``tiles.macro_features``).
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
        cfg = self.config = config or LearningConfig()
        self.names = tuple(names)
        self.n_primitives = n_primitives
        capacity = len(subgoals) if macro_capacity is None else macro_capacity
        self.coder = TileCoder(
            self.names,
            features or main_features(cfg.main_features, scenario.sensors, scenario.n_rooms),
        )
        self.macro_coder = TileCoder(
            self.names,
            macro_features_spec
            or macro_features(scenario.sensors, scenario.n_rooms, kind=cfg.macro_features),
        )
        self.q = ActionValues(
            self.coder.size, n_primitives, self.coder.n_active, cfg.initial_value,
            capacity=n_primitives + capacity,
        )  # fmt: skip
        self.bank = MacroBank(
            self.macro_coder.size, n_primitives, self.macro_coder.n_active, capacity,
            self._macro_entries(),
        )  # fmt: skip
        self._settings = R.build_settings(
            cfg, n_primitives, self.coder.n_active, self.macro_coder.n_active,
            admissible_bounds(scenario, self.names), **self._clustering_settings(),
        )  # fmt: skip
        self._started = False
        self._state = R.new_state(n_primitives)
        self._forced: deque[int] = deque()
        self._flat: tuple | None = None
        self.seed(seed)  # a subclass's own streams too
        self._no_acquire: tuple | None = None
        self._frozen = 0
        self._work = self._new_workspace(capacity)
        for g in subgoals:
            self.add_macro(g)

    def _macro_entries(self) -> tuple[tuple[int, ...], ...] | None:
        """Per tiling of the macros' coding, the entries it reads, for a coding whose macros
        each read only the tiling over their subgoal's entry (``MacroBank``'s ``by_entry``)."""
        spec = self.macro_coder.spec
        if not spec.by_entry:
            return None
        return tuple(tuple(self.names.index(v) for v in t.variables) for t in spec.tilings)

    def _clustering_settings(self) -> dict:
        """The clustering entries of the settings (``records.build_settings``): none here."""
        return {}

    def _new_workspace(self, capacity: int) -> R.Workspace:
        """The step's buffers, the replay memory and the eligibility traces (kept across
        rebinds)."""
        cfg = self.config
        n_a, n_m = self.coder.n_active, self.macro_coder.n_active
        memory = cfg.macro_replay_memory if cfg.macro_replay else 1
        return self._workspace(
            phi=np.zeros(n_a, dtype=np.int64), phi_m=np.zeros(n_m, dtype=np.int64),
            macro_phi=np.zeros(n_a, dtype=np.int64),
            replay_idx=np.zeros((memory, 2, n_m), dtype=np.int64),
            replay_obs=np.zeros((memory, len(self.names))),
            replay_meta=np.zeros((memory, 2), dtype=np.int64),
            trace_rows=np.zeros((cfg.trace_length, n_a + 1), dtype=np.int64),
            trace_e=np.zeros(cfg.trace_length),
        )  # fmt: skip

    def _workspace(self, **kept: np.ndarray) -> R.Workspace:
        """A workspace sized for the current columns and macro slots, around the state it
        keeps from step to step (``records.WORKSPACE_KEPT``: features, replay memory, traces)."""
        cap = max(1, self.bank.capacity)
        cols = self.q._w.shape[1]
        phi, phi_m = kept["phi"], kept["phi_m"]
        return R.Workspace(
            phi2=np.zeros_like(phi), phi2_m=np.zeros_like(phi_m), q2=np.zeros(cols),
            qm2=np.zeros((cap, self.n_primitives)), status=np.zeros((3, cap), dtype=np.bool_),
            options=np.zeros(cols, dtype=np.int64),
            ties=np.zeros(max(cols, self.n_primitives), dtype=np.int64), choice=np.zeros(cols),
            replay_status=np.zeros((2, cap), dtype=np.bool_),
            replay_q=np.zeros((cap, self.n_primitives)), **kept,
        )  # fmt: skip

    # ---- scalar state (views of the state arrays the compiled step shares) ---------------------
    t = _Slot(R.I_T, "Steps learnt from.")
    running_macro = _Slot(R.I_RUNNING, "Index of the running macro, or -1.")

    @property
    def pending_action(self) -> int | None:
        """The action the agent chose last (the one a resumed run takes first), or ``None``
        before ``start``."""
        return int(self._state.ints[R.I_ACTION]) if self._started else None

    @property
    def macros_reached(self) -> np.ndarray:
        """Per macro, whether its subgoal holds in the observation of the last choice, as the
        compiled step found it (a view; for observers, which need not test it again)."""
        self._records()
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
        """Add a macro: own values all zero, main values at the primitives' initial value."""
        self.q.add_action()
        self._state.ints[R.I_NCOL] = self.q.n_actions
        self._flat = None
        return self.bank.add(subgoal, created_at=self.t)

    def remove_macro(self, index: int) -> MacroRecord:
        """Drop a macro and its column of main values (a running one is stopped first); return
        its record, which keeps its counts."""
        if self.running_macro == index:
            self.running_macro = -1
        elif self.running_macro > index:
            self.running_macro -= 1
        self.q.remove_action(self.n_primitives + index)
        self._state.ints[R.I_NCOL] = self.q.n_actions
        self._flat = None
        return self.bank.remove(index)

    # ---- the interface -------------------------------------------------------------------------
    def seed(self, seed: np.random.SeedSequence | int) -> None:
        """Reset the agent's random generator."""
        self._rng = RandomStream(seed)
        self._flat = None

    def start(self, obs: np.ndarray) -> int:
        """Choose the first action.

        Raises:
            ConfigError: for an observation of another length, or with an entry that is not
                finite or far outside the observation space (``admissible_bounds``).
        """
        obs = self._checked(obs)
        self.running_macro = -1
        self._state.ints[R.I_TRACE_N] = 0  # an episode's start: no trace reaches back past it
        self._started = True
        return self._act(obs, R.ACT_FEATURES | R.ACT_VALUES)

    def step(self, reward: float, obs: np.ndarray) -> int:
        """Learn from ``(s, a, r, s')`` and return the next primitive action.

        Raises:
            ConfigError: before ``start``, or for an observation ``start`` would refuse.
        """
        return self._step(reward, self._readable(obs), R.MODE_ACT | self._frozen)

    def _readable(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` when a started agent may read it as it is (a 1-d float64 array), else what
        ``_guard`` makes of it (or refuses)."""
        if self._started and type(obs) is np.ndarray and obs.dtype is _F64 and obs.ndim == 1:
            return obs
        return self._guard(obs)

    @property
    def learning(self) -> bool:
        """Whether steps learn (``False``: an evaluation; the values, macros and clusters stay
        as they are, and macros still run and end)."""
        return not self._frozen

    @learning.setter
    def learning(self, on: bool) -> None:
        self._frozen = 0 if on else R.MODE_FROZEN

    def set_epsilon(self, epsilon: float) -> None:
        """Explore with probability ``epsilon`` from now on (an evaluation's; ``config`` keeps
        the one it learnt with)."""
        from acquire_pymunk._checks import check_number

        check_number("epsilon", epsilon, 0.0, 1.0)
        self._settings.floats[R.G_EPSILON] = epsilon

    def force_choices(self, columns: Iterable[int]) -> None:
        """Script the next ε-greedy choices: each of ``columns`` (a primitive, or
        ``n_primitives + m`` to start macro ``m``) replaces one choice, in order, and draws no
        random number. For tests and demonstrations; choices made by a running macro are not
        replaced."""
        self._forced.extend(int(c) for c in columns)

    # ---- the compiled step ---------------------------------------------------------------------
    def _records(self) -> tuple:
        """The compiled step's records (:data:`~.kernels.records.STEP_RECORDS`) as flat arrays:
        the one place they are assembled, again whenever an array in them was reallocated
        (new columns, more macros or clusters), which ``_flat = None`` asks for. The step's
        buffers are then new (zero): a macro added or removed, or a grown cluster table, makes
        the next step's intra-option update skip every macro, as it always has (the golden
        digests pin it)."""
        if self._flat is not None:
            return self._flat
        w = self._work  # fresh buffers around what is kept from step to step
        self._work = self._workspace(**{k: getattr(w, k) for k in R.WORKSPACE_KEPT})
        self._flat = self._bound()
        return self._flat

    def _bound(self) -> tuple:
        """The records around the current workspace, as flat arrays (a loaded agent is bound
        again by this, its buffers kept as they were saved)."""
        return flat_records(
            self._settings, self._state, R.Stream(self._rng.raw, self._rng.state),
            R.Values(self.q._w, self.q.touched, self.q.column_init, self.bank._rows),
            self.coder.packed(), self.macro_coder.packed(), self._work,
            R.Subgoals(*self.bank.subgoal_codes), self.bank.stats, self._clusters(),
        )  # fmt: skip

    def _clusters(self) -> R.Clusters:
        """The clustering record (placeholders: this agent does not cluster)."""
        z = np.zeros(1, dtype=np.int64)
        return R.Clusters(
            centres=np.zeros((1, 1)), counts=z, cidx=z, cweight=np.zeros(1), vec=np.zeros(1),
            grid_dims=z, head=z, links=np.zeros((4, 1), dtype=np.int64),
            q=np.zeros((2, 1), dtype=np.int64),
        )  # fmt: skip

    def _force_next(self) -> None:
        if self._state.ints[R.I_FORCE] < 0:
            self._state.ints[R.I_FORCE] = self._forced.popleft()

    def _guard(self, obs: object) -> np.ndarray:
        """The slow path of a step's checks: before ``start``, or an observation that is not a
        1-D float64 array (it is converted, or refused)."""
        if not self._started:
            raise ConfigError("step", "before start", "call start(obs) first")
        return self._checked(obs)

    def _step(self, reward: float, obs: np.ndarray, mode: int) -> int:
        """One step of ``kernels.step.agent_step`` (the agent's hot path: kept lean). The step
        refuses a reward or an observation entry that is not finite or outside the bounds,
        before it changes anything."""
        args = self._flat or self._records()
        self._rng.reserve()
        if self._forced:
            self._force_next()
        try:
            r = float(reward)
        except (TypeError, ValueError, OverflowError):
            raise ConfigError("reward", reward, "must be a finite number") from None
        action = step_flat(obs, r, mode, *args)
        if action == _BAD:
            if r - r != 0.0:
                raise ConfigError("reward", reward, "must be a finite number")
            self._checked(obs)  # raises, naming the entry
        return action

    def _act(self, obs: np.ndarray, mode: int) -> int:
        """A choice outside a learning step (``kernels.step.agent_act``)."""
        args = self._flat or self._records()
        self._rng.reserve()
        if self._forced:
            self._force_next()
        return act_flat(obs, mode, *args)

    def _checked(self, obs: object) -> np.ndarray:
        """``obs`` as the compiled step reads it, or a ConfigError naming what is wrong."""
        return checked_observation(obs, R.observation_bounds(self._settings), self.names)

    # ---- the run's compiled loop (``learning.run``) ----------------------------------------------
    def loop_chunk(self) -> Callable[..., tuple] | None:
        """Steps of a run in compiled code: ``chunk(t, end, action, world, recorder)`` runs
        ``kernels.loop.run_macro_q`` (see ``learning.run``); ``None`` where the loop would not
        be this agent's step: a subclass that changed :meth:`step`, or scripted choices."""
        if type(self).step is not MacroQAgent.step or self._forced:
            return None
        return self._chunk

    def _chunk(self, t: int, end: int, action: int, world: tuple, recorder: tuple) -> tuple:
        acquire = self._loop_record()
        return run_macro_q_flat(t, end, action, *world, *recorder, *acquire,
                                *(self._flat or self._records()))  # fmt: skip

    def _loop_record(self) -> tuple:
        """The loop's acQuire record (``kernels.loop.Acquire``): placeholders here."""
        if self._no_acquire is None:
            z = np.zeros(1, dtype=np.int64)
            self._no_acquire = (np.zeros(3), z, z.copy(), np.zeros(4, dtype=np.int64))
        self._no_acquire[3][3] = not self.learning
        return self._no_acquire

    def loop_refill(self) -> None:
        """Refill the random stream (the loop stops when it runs low)."""
        self._rng.reserve()

    def loop_synced(self) -> None:
        """Bring the Python views up to date after the loop ran (nothing to do here)."""
