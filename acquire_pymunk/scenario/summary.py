"""The human-readable summary of a scenario (``acquire-pymunk scenario show``)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from acquire_pymunk.scenario.model import Scenario

__all__ = ["scenario_summary"]


def scenario_summary(s: Scenario) -> str:
    """A short human-readable description of ``s``."""
    x0, y0, x1, y1 = s.bounds
    lines = [
        f"scenario {s.name}" + (f" ({s.source})" if s.source else ""),
        *([f"  {s.description}"] if s.description else []),
        f"  world      [{x0:g}, {x1:g}] x [{y0:g}, {y1:g}] ft, "
        f"{s.n_rooms} rooms, {s.n_doors} doors, "
        + (f"{len(s.obstacles)} obstacles, " if s.obstacles else "")
        + f"{len(s.walls)} wall segments",
    ]
    for i, r in enumerate(s.rooms):
        lines.append(
            f"  room {i} {r.name:<4} [{r.min[0]:g}, {r.max[0]:g}] x [{r.min[1]:g}, {r.max[1]:g}]"
            f"  doors {list(s.room_doors[i])}"
        )
    for i, d in enumerate(s.doors):
        lines.append(
            f"  door {i} {d.rooms[0]}-{d.rooms[1]} centre ({d.center[0]:g}, {d.center[1]:g}) "
            f"width {d.width:g}"
        )
    for i, o in enumerate(s.obstacles):
        lines.append(f"  obstacle {i} [{o.min[0]:g}, {o.max[0]:g}] x [{o.min[1]:g}, {o.max[1]:g}]")
    rb, dy, fd, sn = s.robot, s.dynamics, s.food, s.sensors
    lines += [
        f"  robot      radius {rb.radius:g}, start ({rb.start[0]:g}, {rb.start[1]:g}), "
        f"heading {math.degrees(rb.heading):g} deg",
        f"  dynamics   friction {dy.friction:g}, max speed {dy.max_speed:g}, "
        f"max turn {dy.max_angular_speed:.6g} rad/step, {dy.n_actions} actions",
        f"  food       first ({fd.start[0]:g}, {fd.start[1]:g}), eat within {fd.eat_radius:g}, "
        f"respawn {fd.respawn.value}" + (f" in rooms {', '.join(fd.rooms)}" if fd.rooms else ""),
        *_schedule(fd.phases),
        f"  sensors    sonars {list(sn.sonar_bearings_deg)} deg, range {sn.sonar_range:g}; "
        f"food range {sn.food_range:g}",
    ]
    return "\n".join(lines)


def _schedule(phases: tuple) -> list[str]:
    """The food's schedule in a line or two (its phases' rooms, a run of equal lengths once)."""
    if not phases:
        return []
    lengths = {p.steps for p in phases}
    every = f"every {phases[0].steps:,} steps" if len(lengths) == 1 else "after each phase"
    cycle = sum(p.steps for p in phases)
    shown = " ".join("".join(p.rooms) if all(len(r) == 1 for r in p.rooms) else
                     "+".join(p.rooms) for p in phases[:12])  # fmt: skip
    more = f" ... ({len(phases)} phases)" if len(phases) > 12 else ""
    return [f"  schedule   the food's rooms change {every}, cycling every {cycle:,}: {shown}{more}"]
