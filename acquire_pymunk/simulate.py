"""Roll out simple policies in the foraging environment and save what happened as pictures.

Used by ``acquire-pymunk simulate``; the policies here are for looking at the world, not for learning.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path

import numpy as np

from acquire_pymunk.env import ForagingEnv
from acquire_pymunk.errors import ConfigError

__all__ = ["Policy", "Trajectory", "make_policy", "rollout", "save_animation", "save_trajectory"]


class Policy(StrEnum):
    """Built-in policies for ``acquire-pymunk simulate``."""

    RANDOM = "random"
    """Uniformly random primitive actions."""
    FORWARD = "forward"
    """Drive forward; turn left near a wall (a forward sonar under 1.5 ft, or just bumped)."""


class _Wanderer:
    """The ``forward`` policy: cruise at 0.3 ft/step, turn left for a while at walls."""

    def __init__(self, names: tuple[str, ...]) -> None:
        self.front = [names.index(k) for k in ("sonar_0", "sonar_30", "sonar_-30")]
        self.speed = names.index("speed")
        self.omega = names.index("angular_velocity")
        self.turning = 0
        self.was_moving = False

    def __call__(self, obs: np.ndarray) -> int:
        v, w = obs[self.speed], obs[self.omega]
        bumped = self.was_moving and v == 0.0
        self.was_moving = v > 0.0
        if bumped:
            self.turning = 3
        if self.turning or min(obs[self.front]) < 1.5:
            self.turning = max(0, self.turning - 1)
            return 11 if w < 0.15 else 0  # turn left, at most ~9 degrees a step
        if abs(w) > 0.06:  # the way is clear: brake the turn; friction decays the rest
            return 8 if w > 0 else 11
        return 5 if v < 0.3 else 0


def make_policy(
    kind: Policy | str, env: ForagingEnv, rng: np.random.Generator
) -> Callable[[np.ndarray], int]:
    """A function from observation to action for ``kind``."""
    try:
        kind = Policy(kind)
    except ValueError:
        allowed = ", ".join(p.value for p in Policy)
        raise ConfigError("policy", kind, f"must be one of {allowed}") from None
    n = int(env.action_space.n)
    if kind is Policy.RANDOM:
        return lambda obs: int(rng.integers(n))
    return _Wanderer(env.observation_names)


@dataclass(frozen=True)
class Trajectory:
    """What a rollout recorded, one entry per step (index 0 is the reset state)."""

    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    food_x: np.ndarray
    food_y: np.ndarray
    reward: np.ndarray
    sonar: np.ndarray

    @property
    def eaten_at(self) -> np.ndarray:
        """Indices of the steps on which the robot ate."""
        return np.flatnonzero(self.reward > 0)


def rollout(env: ForagingEnv, policy: Policy | str, steps: int, seed: int) -> Trajectory:
    """Run ``policy`` for ``steps`` steps from ``env.reset(seed=seed)`` and record the trajectory."""
    if steps < 1:
        raise ConfigError("steps", steps, "must be at least 1")
    root = np.random.SeedSequence(seed)
    env_seed, policy_seed = root.spawn(2)
    act = make_policy(policy, env, np.random.default_rng(policy_seed))
    n_sonar = len(env.scenario.sensors.sonar_bearings_deg)
    rec = np.zeros((steps + 1, 6))
    sonar = np.zeros((steps + 1, n_sonar))
    obs, info = env.reset(seed=int(env_seed.generate_state(1)[0]))

    def record(t: int, obs: np.ndarray, info: dict, reward: float) -> None:
        s = info["state"]
        rec[t] = (s["x"], s["y"], s["theta"], info["food"][0], info["food"][1], reward)
        sonar[t] = obs[:n_sonar]

    record(0, obs, info, 0.0)
    for t in range(1, steps + 1):
        obs, reward, _, _, info = env.step(act(obs))
        record(t, obs, info, float(reward))
    return Trajectory(*(rec[:, i].copy() for i in range(6)), sonar=sonar)


def save_trajectory(env: ForagingEnv, traj: Trajectory, path: Path, title: str) -> Path:
    """Save the path coloured by time as a PNG."""
    from acquire_pymunk.render import trajectory_figure

    fig = trajectory_figure(env.scenario, traj.x, traj.y, traj.eaten_at, title=title)
    fig.savefig(path)
    return path


def save_animation(
    env: ForagingEnv, traj: Trajectory, path: Path, title: str, max_frames: int = 300
) -> Path:
    """Save the rollout as a GIF (Pillow) or MP4 (ffmpeg), at most ``max_frames`` frames.

    Raises:
        ConfigError: for another suffix, or ``.mp4`` where ffmpeg is not installed.
    """
    from matplotlib.animation import FFMpegWriter

    from acquire_pymunk.dynamics import RobotState
    from acquire_pymunk.render import WorldRenderer

    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ConfigError("out", str(path), "animations are .gif or .mp4")
    if suffix == ".mp4" and not FFMpegWriter.isAvailable():
        raise ConfigError(
            "out",
            str(path),
            "writing .mp4 needs the ffmpeg program on PATH (e.g. apt-get install ffmpeg); "
            "use a .gif or .png file instead",
        )
    renderer = WorldRenderer(env.scenario)
    fps = env.metadata["render_fps"]
    n = len(traj.x)
    steps = np.unique(np.linspace(0, n - 1, min(n, max(1, max_frames))).round().astype(int))

    def frames():
        for t in steps.tolist():
            state = RobotState(traj.x[t], traj.y[t], traj.theta[t], 0.0, 0.0)
            food = (traj.food_x[t], traj.food_y[t])
            eaten = int(np.sum(traj.reward[: t + 1]))
            yield state, food, traj.sonar[t], f"{title}  t={t} ate={eaten}"

    if suffix == ".gif":
        from PIL import Image  # Pillow comes with matplotlib

        images = [Image.fromarray(renderer.draw(*frame)) for frame in frames()]
        images[0].save(path, save_all=True, append_images=images[1:], duration=1000 // fps, loop=0)
        return path
    writer = FFMpegWriter(fps=fps)
    with writer.saving(renderer.fig, str(path), dpi=renderer.fig.dpi):
        for frame in frames():
            renderer.update(*frame)
            writer.grab_frame()
    return path
