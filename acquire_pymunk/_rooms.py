"""Which room holds a point: the one rule that the scenario model and the compiled world share.

Rooms are rows ``(x0, y0, x1, y1, cx, cy)`` of ``Scenario.room_boxes``: closed rectangles and their
centres.
"""

from __future__ import annotations

from acquire_pymunk._compiled import kernel

__all__ = ["room_at"]


@kernel
def room_at(rooms, x, y, previous):
    """Index of the room holding ``(x, y)``, ``previous`` first if it holds it (a point on a
    shared boundary stays where it was); -1 for a point outside every room."""
    if previous >= 0:
        r = rooms[previous]
        if r[0] <= x <= r[2] and r[1] <= y <= r[3]:
            return previous
    for i in range(rooms.shape[0]):
        r = rooms[i]
        if r[0] <= x <= r[2] and r[1] <= y <= r[3]:
            return i
    return -1
