"""Watching a trained agent: its path coloured by the running macro, each macro's subgoal region.

:func:`watch` runs a (saved) agent with learning off and records every step: the pose, the food,
the sonars, which macro chose the action, and where each macro's subgoal held. :func:`save_watch`
draws that as a still (``.png``) or an animation (``.gif``), with matplotlib (and the Pillow it
brings) only.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.scenario import Scenario

__all__ = ["Watch", "save_watch", "watch"]

_FREE = "#9a9a9a"
"""The path's colour where no macro runs."""


@dataclass(frozen=True)
class Watch:
    """What :func:`watch` recorded (index 0 is the start)."""

    pose: np.ndarray
    """``(steps + 1, 3)``: x, y, θ."""
    food: np.ndarray
    """``(steps + 1, 2)``."""
    sonar: np.ndarray
    reward: np.ndarray
    running: np.ndarray
    """The macro that chose each step's action (-1: a primitive choice); entry 0 is -1."""
    macro_names: list[str]
    regions: np.ndarray
    """``(macros, ny, nx)``: steps at which each macro's subgoal held, per 1-ft tile."""


def watch(agent: Any, scenario: Scenario, steps: int = 2_000, seed: int = 0,
          epsilon: float = 0.0, backend: str = "pymunk") -> Watch:  # fmt: skip
    """Run ``agent`` (learning off, ε-greedy with ``epsilon``) for ``steps`` steps and record it."""
    from acquire_pymunk.discovery.inverse import SubgoalMap
    from acquire_pymunk.env import ForagingEnv
    from acquire_pymunk.learning.kernels.history import map_tile

    if steps < 1:
        raise ConfigError("steps", steps, "must be at least 1")
    env = ForagingEnv(scenario, backend=backend)
    if hasattr(agent, "learning"):
        agent.learning = False
        agent.set_epsilon(epsilon)
    root = np.random.SeedSequence(seed)
    env_seed, agent_seed = root.spawn(2)
    agent.seed(agent_seed)
    obs, info = env.reset(seed=int(env_seed.generate_state(1)[0]))
    grid = SubgoalMap(scenario)
    n_m, n_s = len(agent.macros), len(scenario.sensors.sonar_bearings)
    rec = np.zeros((steps + 1, 7))
    sonar, running = np.zeros((steps + 1, n_s)), np.full(steps + 1, -1, dtype=np.int64)
    regions = np.zeros((n_m, grid.ny, grid.nx), dtype=np.int64)

    def record(t: int, reward: float) -> None:
        s = info["state"]
        rec[t] = (s["x"], s["y"], s["theta"], *info["food"], reward, 0.0)
        sonar[t] = obs[:n_s]
        reached = getattr(agent, "macros_reached", None)
        if n_m and reached is not None:
            iy, ix = map_tile(grid.grid, s["x"], s["y"])
            regions[np.asarray(reached, dtype=bool)[:n_m], iy, ix] += 1

    action = agent.start(obs)
    record(0, 0.0)
    for t in range(1, steps + 1):
        running[t] = agent.running_macro
        obs, reward, _, _, info = env.step(action)
        action = agent.step(reward, obs)
        record(t, float(reward))
    return Watch(rec[:, :3].copy(), rec[:, 3:5].copy(), sonar, rec[:, 5].copy(), running,
                 [m.name for m in agent.macros], regions)  # fmt: skip


def _colours(n: int) -> list[str]:
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


def _draw_regions(ax, scenario: Scenario, w: Watch) -> None:
    """Each macro's subgoal region: the tiles holding at least 10 % of its busiest tile's steps
    in its subgoal (``inverse.subgoal_tiles``), in the macro's colour."""
    from matplotlib.colors import to_rgba

    from acquire_pymunk.discovery.inverse import subgoal_tiles

    x0, y0 = scenario.bounds[:2]
    colours = _colours(len(w.macro_names))
    for m, name in enumerate(w.macro_names):
        mask = subgoal_tiles(w.regions[m])
        if mask.any():
            image = np.zeros((*mask.shape, 4))
            image[mask] = to_rgba(colours[m], 0.25)
            extent = (x0, x0 + mask.shape[1], y0, y0 + mask.shape[0])
            ax.imshow(image, origin="lower", extent=extent, zorder=1, interpolation="nearest")
        ax.plot([], [], "s", color=colours[m], alpha=0.6, label=name)
    if w.macro_names:
        ax.legend(loc="upper right", fontsize=7, title="macros (path: running)", title_fontsize=7)


def _draw_path(ax, w: Watch, upto: int):
    """The path up to step ``upto``, grey where no macro ran, else in the running macro's
    colour; the artist (None for a single point)."""
    from matplotlib.collections import LineCollection

    pts = w.pose[: upto + 1, :2]
    if len(pts) < 2:
        return None
    colours = _colours(len(w.macro_names))
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    cols = [_FREE if r < 0 else colours[r] for r in w.running[1 : upto + 1].tolist()]
    return ax.add_collection(LineCollection(segs, colors=cols, lw=1.2, zorder=3))


def save_watch(scenario: Scenario, w: Watch, path: str | Path, title: str,
               max_frames: int = 200) -> Path:  # fmt: skip
    """Save ``w`` as a still (``.png``: the whole path) or an animation (``.gif``).

    Raises:
        ConfigError: for another suffix.
    """
    from acquire_pymunk.dynamics import RobotState
    from acquire_pymunk.render import WorldRenderer, draw_robot, draw_world, new_figure

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".png", ".gif"):
        raise ConfigError("out", str(path), "must end in .png or .gif")
    eaten = np.cumsum(w.reward).astype(int)
    n = len(w.reward)
    if suffix == ".png":
        fig, ax = new_figure(scenario, 7.0)
        draw_world(ax, scenario, food=False)
        _draw_regions(ax, scenario, w)
        _draw_path(ax, w, n - 1)
        draw_robot(ax, scenario, RobotState(*w.pose[-1], 0.0, 0.0))
        ax.set_title(f"{title}: {n - 1} steps, ate {eaten[-1]}")
        fig.savefig(path)
        return path
    from PIL import Image  # Pillow comes with matplotlib

    renderer = WorldRenderer(scenario)
    _draw_regions(renderer.ax, scenario, w)
    frames, line = [], None
    for t in np.unique(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int)).tolist():
        if line is not None:
            line.remove()
        line = _draw_path(renderer.ax, w, t)
        macro = "" if w.running[t] < 0 else f"  {w.macro_names[w.running[t]]}"
        image = renderer.draw(RobotState(*w.pose[t], 0.0, 0.0), tuple(w.food[t]), w.sonar[t],
                              f"{title}  t={t} ate={eaten[t]}{macro}")  # fmt: skip
        frames.append(Image.fromarray(image))
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=66, loop=0)
    return path
