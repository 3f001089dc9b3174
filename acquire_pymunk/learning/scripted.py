"""``ScriptedForager``: a hand-written controller with no learning, the ceiling on the plots."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.agents import checked_observation
from acquire_pymunk.learning.kernels.loop import run_scripted_flat
from acquire_pymunk.learning.kernels.steer import scripted_act
from acquire_pymunk.learning.options import MacroRecord

__all__ = ["CRUISE_SPEED", "TURN_GAIN", "ScriptedForager"]

TURN_GAIN = 0.5
"""The controller's desired angular velocity per radian of bearing error (1/step)."""
CRUISE_SPEED = 0.45
"""The controller's speed when its target is straight ahead (ft/step)."""


@dataclass
class ScriptedForager:
    """Steer to the food when it is in the robot's room, else to the nearest doorway; no learning.

    A proportional controller on the bearing (``kernels.steer.scripted_act``): it turns until the target
    is ahead, then accelerates to a cruising speed that drops when the target is off to the side
    or a wall is close ahead.

    Args:
        names: the observation's entry names.
        turn_gain: desired angular velocity per radian of bearing error.
        cruise_speed: speed when the target is straight ahead, ft/step.
        ahead_sonar: the sonar that says a wall is close ahead (default ``sonar_0`` where the
            robot has one; with none, the controller does not slow down for walls).
        bounds: ``(2, entries)``, the range it accepts of each entry (``agents.admissible_bounds``;
            default: any finite number).
    """

    names: tuple[str, ...]
    turn_gain: float = TURN_GAIN
    cruise_speed: float = CRUISE_SPEED
    ahead_sonar: str | None = None
    bounds: np.ndarray | None = None
    macros: list[MacroRecord] = field(default_factory=list)
    running_macro: int = -1

    def __post_init__(self) -> None:
        n = self.names
        ahead = self.ahead_sonar or ("sonar_0" if "sonar_0" in n else None)
        self.entries = np.array(
            [n.index(k) for k in ("food_visible", "food_bearing", "door_bearing", "speed",
                                  "angular_velocity", "food_eaten_in_room")]
            + [n.index(ahead) if ahead is not None else -1],
            dtype=np.int64,
        )  # fmt: skip
        """The entries the controller reads (``kernels.steer.S_*``)."""
        self.params = np.array([self.turn_gain, self.cruise_speed], dtype=np.float64)
        if self.bounds is None:
            big = np.finfo(np.float64).max
            self.bounds = np.array([[-big] * len(n), [big] * len(n)])

    def seed(self, seed: np.random.SeedSequence | int) -> None:
        """Nothing to seed: the controller is deterministic."""

    def start(self, obs: np.ndarray) -> int:
        """First action."""
        return self._act(obs)

    def step(self, reward: float, obs: np.ndarray) -> int:
        """Next action (no learning; the reward must still be a finite number)."""
        if not isinstance(reward, int | float | np.number) or not np.isfinite(reward):
            raise ConfigError("reward", reward, "must be a finite number")
        return self._act(obs)

    def loop_chunk(self) -> Callable[..., tuple] | None:
        """Steps of a run in compiled code (``kernels.loop.run_scripted``; see
        ``learning.run``); ``None`` for a subclass that changed the controller."""
        cls = type(self)
        if cls.step is not ScriptedForager.step or cls._act is not ScriptedForager._act:
            return None
        return self._chunk

    def _chunk(self, t: int, end: int, action: int, world: tuple, recorder: tuple) -> tuple:
        return run_scripted_flat(t, end, action, self.entries, self.params, self.bounds, *world,
                                 *recorder)  # fmt: skip

    def loop_refill(self) -> None:
        """Nothing to refill: the controller draws no random numbers."""

    def loop_synced(self) -> None:
        """Nothing to bring up to date."""

    def _act(self, obs: np.ndarray) -> int:
        obs = checked_observation(obs, self.bounds, self.names)
        return int(scripted_act(obs, self.entries, self.params, self.bounds))
