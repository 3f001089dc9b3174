"""Matplotlib drawings of worlds (Agg canvas, no pyplot state). Imported only by those who draw.

Every function takes data and returns or fills a :class:`matplotlib.figure.Figure`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from acquire_pymunk.dynamics import RobotState
from acquire_pymunk.scenario import Scenario

__all__ = [
    "WorldRenderer",
    "draw_robot",
    "draw_world",
    "new_figure",
    "trajectory_figure",
    "world_figure",
]

WALL_COLOUR = "#222222"
DOOR_COLOUR = "#2a9d8f"
FOOD_COLOUR = "#e76f51"
ROBOT_COLOUR = "#264653"


def new_figure(scenario: Scenario, width_in: float = 6.0, dpi: int = 100) -> tuple[Figure, Axes]:
    """A figure with one axes sized to the world's aspect ratio, on an Agg canvas."""
    x0, y0, x1, y1 = scenario.bounds
    aspect = (y1 - y0 + 2.0) / (x1 - x0 + 2.0)
    fig = Figure(figsize=(width_in, max(2.0, width_in * aspect)), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_aspect("equal")
    ax.set_xlim(x0 - 0.5, x1 + 0.5)
    ax.set_ylim(y0 - 0.5, y1 + 0.5)
    ax.set_xlabel("x (ft)")
    ax.set_ylabel("y (ft)")
    return fig, ax


def draw_world(
    ax: Axes,
    scenario: Scenario,
    *,
    labels: bool = True,
    food: bool = True,
    wall_colour: str = WALL_COLOUR,
    door_colour: str = DOOR_COLOUR,
    label_colour: str = "#666666",
    outline: str | None = None,
    zorder: float = 2.0,
) -> None:
    """Draw walls, doorways (dashed), room names and the first food position onto ``ax``.

    Args:
        outline: a colour to stroke around walls, doorways and names, so they stay visible on
            top of an image of any brightness.
        zorder: drawing order of walls, doorways and names (above an image: > 1).
    """
    effects = None
    if outline is not None:
        from matplotlib import patheffects

        effects = [patheffects.withStroke(linewidth=4.5, foreground=outline)]
    for w in scenario.walls:
        ax.plot(
            [w.x0, w.x1], [w.y0, w.y1], color=wall_colour, lw=2.5, solid_capstyle="butt",
            path_effects=effects, zorder=zorder,
        )  # fmt: skip
    for o in scenario.obstacles:
        ax.fill(
            [o.min[0], o.max[0], o.max[0], o.min[0]], [o.min[1], o.min[1], o.max[1], o.max[1]],
            color=wall_colour, alpha=0.35, lw=0, zorder=zorder,
        )  # fmt: skip
    for op in scenario.door_openings:
        lo, hi = op.span
        if op.orientation == "vertical":
            xs, ys = [op.coordinate, op.coordinate], [lo, hi]
        else:
            xs, ys = [lo, hi], [op.coordinate, op.coordinate]
        ax.plot(
            xs, ys, color=door_colour, lw=2.0, ls=(0, (2, 2)), path_effects=effects, zorder=zorder
        )
    if labels:
        for room in scenario.rooms:
            ax.text(
                room.min[0] + 0.4,
                room.max[1] - 0.4,
                room.name,
                ha="left",
                va="top",
                fontsize=12,
                color=label_colour,
                fontweight="bold",
                path_effects=effects,
                zorder=zorder,
            )
    if food:
        fx, fy = scenario.food.start
        ax.plot([fx], [fy], "o", color=FOOD_COLOUR, ms=8, label="food")


def draw_robot(
    ax: Axes,
    scenario: Scenario,
    state: RobotState,
    sonar: Sequence[float] | np.ndarray | None = None,
) -> None:
    """Draw the robot's disk and heading and, if given, its sonar rays (readings in feet)."""
    from matplotlib.patches import Circle

    r = scenario.robot.radius
    ax.add_patch(Circle((state.x, state.y), r, fc=ROBOT_COLOUR, ec="white", lw=1.0, zorder=5))
    hx, hy = state.x + r * math.cos(state.theta), state.y + r * math.sin(state.theta)
    ax.plot([state.x, hx], [state.y, hy], color="white", lw=2.0, zorder=6)
    if sonar is not None:
        for bearing, dist in zip(scenario.sensors.sonar_bearings, sonar, strict=True):
            a = state.theta + bearing
            ax.plot(
                [state.x, state.x + dist * math.cos(a)],
                [state.y, state.y + dist * math.sin(a)],
                color=ROBOT_COLOUR,
                lw=0.8,
                alpha=0.6,
                zorder=4,
            )


def world_figure(scenario: Scenario, width_in: float = 6.0) -> Figure:
    """A map of the world with the robot at its start pose."""
    fig, ax = new_figure(scenario, width_in)
    draw_world(ax, scenario)
    x, y = scenario.robot.start
    draw_robot(ax, scenario, RobotState(x, y, scenario.robot.heading, 0.0, 0.0))
    ax.set_title(scenario.name)
    return fig


class WorldRenderer:
    """Draws frames of one world quickly: the static map once, the moving parts per frame.

    Args:
        scenario: the world.
        width_in: figure width in inches.
        dpi: dots per inch of the frames.
    """

    def __init__(self, scenario: Scenario, width_in: float = 6.0, dpi: int = 80) -> None:
        from matplotlib.patches import Circle

        self.scenario = scenario
        self.fig, self.ax = new_figure(scenario, width_in, dpi)
        draw_world(self.ax, scenario, food=False)
        r = scenario.robot.radius
        self._body = Circle((0.0, 0.0), r, fc=ROBOT_COLOUR, ec="white", lw=1.0, zorder=5)
        self.ax.add_patch(self._body)
        (self._heading,) = self.ax.plot([], [], color="white", lw=2.0, zorder=6)
        self._rays = [
            self.ax.plot([], [], color=ROBOT_COLOUR, lw=0.8, alpha=0.6, zorder=4)[0]
            for _ in scenario.sensors.sonar_bearings
        ]
        (self._food,) = self.ax.plot([], [], "o", color=FOOD_COLOUR, ms=8, zorder=3)
        self._food_ring = Circle(
            (0.0, 0.0), scenario.food.eat_radius, fc="none", ec=FOOD_COLOUR, lw=0.8, ls=":"
        )
        self.ax.add_patch(self._food_ring)
        self._title = self.ax.set_title(scenario.name)

    def draw(
        self,
        state: RobotState,
        food: tuple[float, float],
        sonar: Sequence[float] | np.ndarray,
        title: str | None = None,
    ) -> np.ndarray:
        """Render one frame and return it as an ``(H, W, 3)`` uint8 array."""
        self.update(state, food, sonar, title)
        canvas = self.fig.canvas
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()

    def update(
        self,
        state: RobotState,
        food: tuple[float, float],
        sonar: Sequence[float] | np.ndarray,
        title: str | None = None,
    ) -> None:
        """Move the robot, its sonar rays and the food without rendering."""
        x, y, theta = state.x, state.y, state.theta
        r = self.scenario.robot.radius
        self._body.center = (x, y)
        self._heading.set_data([x, x + r * math.cos(theta)], [y, y + r * math.sin(theta)])
        for line, bearing, dist in zip(
            self._rays, self.scenario.sensors.sonar_bearings, sonar, strict=True
        ):
            a = theta + bearing
            line.set_data([x, x + dist * math.cos(a)], [y, y + dist * math.sin(a)])
        self._food.set_data([food[0]], [food[1]])
        self._food_ring.center = food
        if title is not None:
            self._title.set_text(title)


def trajectory_figure(
    scenario: Scenario,
    xs: np.ndarray,
    ys: np.ndarray,
    eaten_at: np.ndarray | None = None,
    title: str | None = None,
    width_in: float = 7.0,
) -> Figure:
    """The robot's path coloured by time, with the places where it ate marked.

    Args:
        scenario: the world.
        xs: x of the robot's centre per step, feet.
        ys: y per step.
        eaten_at: indices of the steps on which food was eaten.
        title: figure title.
        width_in: figure width in inches.
    """
    from matplotlib.collections import LineCollection

    fig, ax = new_figure(scenario, width_in)
    draw_world(ax, scenario, food=False)
    points = np.column_stack([xs, ys])
    segments = np.stack([points[:-1], points[1:]], axis=1)
    lines = LineCollection(segments, cmap="viridis", lw=1.2, zorder=3)
    lines.set_array(np.arange(len(segments)))
    ax.add_collection(lines)
    fig.colorbar(lines, ax=ax, label="step", shrink=0.8)
    if eaten_at is not None and len(eaten_at):
        ax.plot(xs[eaten_at], ys[eaten_at], "*", color=FOOD_COLOUR, ms=10, zorder=4, label="ate")
        ax.legend(loc="upper right", fontsize=8)
    ax.plot([xs[0]], [ys[0]], "s", color=ROBOT_COLOUR, ms=6, zorder=4)
    ax.set_title(title or scenario.name)
    return fig
