"""The n-room generator: square rooms in a row or a grid, a centred door in every shared wall."""

from __future__ import annotations

import math
from typing import Any

from acquire_pymunk.errors import ScenarioError
from acquire_pymunk.scenario.food import FoodSpec, food_schedule
from acquire_pymunk.scenario.model import Scenario
from acquire_pymunk.scenario.parts import (
    MAX_LENGTH,
    MAX_ROOMS,
    Door,
    Layout,
    RobotSpec,
    Room,
    _number,
)

__all__ = ["n_room_scenario"]


def _room_names(n: int) -> list[str]:
    letters = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
    return [letters[i] if n <= len(letters) else f"R{i}" for i in range(n)]


def n_room_scenario(
    n: int,
    layout: Layout = "row",
    *,
    room_size: float = 10.0,
    door_width: float = 3.0,
    name: str | None = None,
    moving_food: int = 0,
    **parts: Any,
) -> Scenario:
    """An ``n``-room world of square rooms in a row or a grid, with a centred door in every shared wall.

    The grid has ``ceil(sqrt(n))`` columns, filled row by row from the bottom left. The robot starts
    in room A as in the paper, 1 ft above its bottom wall and facing up; the first food is at A's
    centre.

    Args:
        n: number of rooms, at least 2.
        layout: ``"row"`` or ``"grid"``.
        room_size: side of each room, feet.
        door_width: width of each door, feet.
        name: scenario name (default ``rooms{n}_{layout}``).
        moving_food: if positive, the food moves: its pair of rooms changes every
            ``moving_food`` steps (:func:`food_schedule` over every room, from A's pair).
        **parts: ``robot``, ``dynamics``, ``food`` or ``sensors`` to replace the paper's defaults.

    >>> s = n_room_scenario(3)
    >>> [d.center for d in s.doors]
    [(10.0, 5.0), (20.0, 5.0)]
    """
    if isinstance(n, bool) or not isinstance(n, int) or not 2 <= n <= MAX_ROOMS:
        raise ScenarioError(
            "n", n, f"an n-room world needs an integer 2 <= n <= {MAX_ROOMS}", "n_room_scenario"
        )
    if layout not in ("row", "grid"):
        raise ScenarioError("layout", layout, "must be 'row' or 'grid'", "n_room_scenario")
    cols = n if layout == "row" else math.ceil(math.sqrt(n))
    names = _room_names(n)
    size = _number("room_size", room_size, positive=True, limit=MAX_LENGTH)
    cells = {(i % cols, i // cols): i for i in range(n)}
    rooms = tuple(
        Room(names[i], (c * size, r * size), ((c + 1) * size, (r + 1) * size))
        for (c, r), i in cells.items()
    )
    doors = []
    for (c, r), i in cells.items():
        if (c + 1, r) in cells:
            doors.append(
                Door(
                    (names[i], names[cells[c + 1, r]]),
                    ((c + 1) * size, (r + 0.5) * size),
                    door_width,
                )
            )
        if (c, r + 1) in cells:
            doors.append(
                Door(
                    (names[i], names[cells[c, r + 1]]),
                    ((c + 0.5) * size, (r + 1) * size),
                    door_width,
                )
            )
    defaults: dict[str, Any] = {
        "robot": RobotSpec(start=(size / 2.0, 1.0)),
        "food": FoodSpec(start=(size / 2.0, size / 2.0)),
    }
    defaults.update(parts)
    description = f"{n} rooms of {size:g} ft in a {layout}, a {door_width:g} ft door in every "
    description += "shared wall"
    if moving_food:
        defaults["food"] = _moving(defaults["food"], names, moving_food)
        description += f"; the food's pair of rooms changes every {moving_food:,} steps"
    return Scenario(
        name=name or f"rooms{n}_{layout}",
        rooms=rooms,
        doors=tuple(doors),
        description=description,
        **defaults,
    )


def _moving(food: FoodSpec, names: list[str], steps: object) -> FoodSpec:
    """``food`` on a schedule of ``steps``-step phases through pairs of rooms, from A's."""
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
        raise ScenarioError(
            "moving_food", steps, "must be a whole number of steps", "n_room_scenario"
        )
    phases = food_schedule(names, steps, first=names[0])
    return FoodSpec(food.start, food.eat_radius, food.respawn, phases=phases)
