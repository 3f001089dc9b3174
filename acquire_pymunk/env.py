"""``ForagingEnv``: the thin Gymnasium adapter over the foraging task and a backend.

The task is continuing: ``terminated`` is always ``False``, and only a ``TimeLimit`` wrapper (if the user
adds one) truncates. The registered id is ``acquire_pymunk/Foraging-v0``:

>>> import gymnasium as gym
>>> import acquire_pymunk
>>> env = gym.make("acquire_pymunk/Foraging-v0", backend="analytic")
>>> obs, info = env.reset(seed=0)
>>> obs.shape, info["room"], env.unwrapped.observation_names[-2:]
((22,), 0, ('speed', 'angular_velocity'))
"""

from __future__ import annotations

import math
import numbers
import operator
from typing import Any, ClassVar, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from acquire_pymunk.backends import Backend, check_state, make_simulator, start_state
from acquire_pymunk.dynamics import RobotState
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.scenario import Scenario, load_scenario
from acquire_pymunk.task import ForagingTask, observation_bounds

__all__ = ["ENV_ID", "ForagingEnv", "register_envs"]

ENV_ID = "acquire_pymunk/Foraging-v0"

_STATE_KEYS = ("x", "y", "theta", "v", "omega")


class ForagingEnv(gym.Env[np.ndarray, np.int64]):
    """The continuous robot foraging task as a Gymnasium environment.

    Args:
        scenario: a scenario, or the bundled name / path of one.
        backend: ``"pymunk"`` or ``"analytic"``.
        render_mode: ``None`` or ``"rgb_array"`` (matplotlib's Agg canvas).

    ``reset(options=...)`` accepts ``{"state": {"x", "y", "theta", "v", "omega"}, "food": [x, y]}``;
    ``x`` and ``y`` are required in ``state``, the rest default to the start heading and rest.
    Every ``info`` holds ``state`` (a dict of the five state entries), ``food`` (x, y), ``room``,
    ``collided``, ``ate`` and ``phase`` (the food schedule's phase; 0 for food that does not
    move: an agent is not meant to read it).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(
        self,
        scenario: Scenario | str = "two_rooms",
        backend: Backend | str = Backend.PYMUNK,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(
                "render_mode",
                render_mode,
                f"must be None or one of {self.metadata['render_modes']}",
            )
        self.scenario = load_scenario(scenario)
        self.sim = make_simulator(self.scenario, backend)  # validates the backend name
        self.backend = Backend(backend)
        self.task = ForagingTask(self.sim)
        self.render_mode = render_mode
        self.action_space = spaces.Discrete(self.scenario.dynamics.n_actions)
        self._n_actions = int(self.action_space.n)
        low, high = observation_bounds(self.scenario)
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self._renderer: Any = None

    @property
    def observation_names(self) -> tuple[str, ...]:
        """Names of the observation entries, in order."""
        return self.task.names

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start the robot (and food) afresh; see the class docstring for ``options``."""
        state, food = self._parse_options(options)  # a bad option leaves the env as it was
        super().reset(seed=seed)
        obs = self.task.reset(self.np_random, state, food)
        return obs.copy(), self._info()

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """One step of the continuing task; ``terminated`` is always ``False``."""
        reward = self.task.step(self._action(action))
        return self.task.obs.copy(), reward, False, False, self._info()

    def advance(self, action: int) -> tuple[np.ndarray, float]:
        """:meth:`step` for a learning loop: no copy, no ``info`` (and a Python ``int`` action
        in range is taken without the full check).

        Returns:
            The observation (the task's own buffer: overwritten by the next step, so read it or
            copy it before stepping again) and the reward.

        Raises:
            ConfigError: for an action outside the action space (nothing moves).
        """
        if type(action) is not int or not 0 <= action < self._n_actions:
            action = self._action(action)
        reward = self.task.step(action)
        return self.task.obs, reward

    def position(self) -> tuple[float, float]:
        """The robot's true centre ``(x, y)`` in feet (for analysis: the agent never sees it)."""
        return self.sim.position

    def render(self) -> np.ndarray | None:
        """An RGB image of the world, robot, sonar rays and food (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None; pass render_mode='rgb_array'")
            return None
        if self._renderer is None:
            from acquire_pymunk.render import WorldRenderer

            self._renderer = WorldRenderer(self.scenario)
        sonar = self.task.obs[: len(self.scenario.sensors.sonar_bearings_deg)]
        return self._renderer.draw(self.sim.state, self.task.food, sonar)

    def close(self) -> None:
        """Release the renderer."""
        self._renderer = None

    # ---- helpers ---------------------------------------------------------------------------
    def _action(self, action: Any) -> int:
        """``action`` as an int: a Python or NumPy integer, or a 0-d integer array."""
        try:  # exactly the integer types (floats, None, strings and 1-element arrays fail)
            a = operator.index(action)
        except TypeError:
            a = -1
        if not 0 <= a < self._n_actions or action is True or action is False:
            raise ConfigError("action", action, f"must be an integer in [0, {self._n_actions})")
        return a

    def _info(self) -> dict[str, Any]:
        s = self.sim.state
        return {
            "state": {"x": s.x, "y": s.y, "theta": s.theta, "v": s.v, "omega": s.omega},
            "food": self.task.food,
            "room": self.task.room,
            "collided": self.task.collided,
            "ate": self.task.ate,
            "phase": self.task.phase,
        }

    def _parse_options(
        self, options: dict[str, Any] | None
    ) -> tuple[RobotState | None, tuple[float, float] | None]:
        if not options:
            return None, None
        if not isinstance(options, dict):
            raise ConfigError("options", options, "must be a dict")
        unknown = [k for k in options if k not in ("state", "food")]
        if unknown:
            raise ConfigError(
                f"options.{unknown[0]}", options[unknown[0]], "unknown option (state, food)"
            )
        state = None
        if options.get("state") is not None:
            raw = options["state"]
            if not isinstance(raw, dict):
                raise ConfigError("options.state", raw, f"must be a dict with keys {_STATE_KEYS}")
            bad = [k for k in raw if k not in _STATE_KEYS]
            if bad:
                raise ConfigError(f"options.state.{bad[0]}", raw, "unknown state key")
            for key in ("x", "y"):
                if key not in raw:
                    raise ConfigError(f"options.state.{key}", None, "is required")
            default = start_state(self.scenario)
            values = []
            for key in _STATE_KEYS:
                value = raw.get(key, getattr(default, key) if key == "theta" else 0.0)
                values.append(_real(f"options.state.{key}", value))
            state = check_state(self.sim, RobotState(*values))
        food = None
        if options.get("food") is not None:
            raw = options["food"]
            nested = isinstance(raw, list | tuple | np.ndarray) and any(
                isinstance(v, list | tuple | np.ndarray) for v in raw
            )
            if not isinstance(raw, list | tuple | np.ndarray) or len(raw) != 2 or nested:
                raise ConfigError("options.food", raw, "must be [x, y]")
            food = (_real("options.food[0]", raw[0]), _real("options.food[1]", raw[1]))
            if not self.scenario.inside(*food):
                raise ConfigError("food", list(food), "must be a point inside the world")
        return state, food


def _real(name: str, value: Any) -> float:
    """A finite real number (Python or NumPy, integer or float; not a bool)."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        raise ConfigError(name, value, "must be a number")
    try:
        value = float(value)
    except OverflowError:  # an integer beyond any float
        raise ConfigError(name, value, "must be finite") from None
    if not math.isfinite(value):
        raise ConfigError(name, value, "must be finite")
    return value


def register_envs() -> None:
    """Register ``acquire_pymunk/Foraging-v0`` (no time limit: the task is continuing)."""
    if ENV_ID not in gym.registry:
        gym.register(
            id=ENV_ID,
            entry_point="acquire_pymunk.env:ForagingEnv",
            kwargs={"scenario": "two_rooms", "backend": "pymunk"},
            max_episode_steps=None,
        )
