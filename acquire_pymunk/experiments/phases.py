"""Food that moves, in results: the food of each phase a run lived through, and its recovery.

A scenario's food schedule (``FoodSpec.phases``) changes the task at fixed steps; a run's curve
(cumulative food at every ``curve_stride`` steps) then tells how much each learner earned in
each phase and how quickly it found the food again after each change: the food of the first
:data:`RECOVERY_STEPS` steps of every phase but the first (*recovery*).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from acquire_pymunk.experiments.results import RunResult
from acquire_pymunk.scenario import Scenario

__all__ = ["RECOVERY_STEPS", "Span", "phase_spans", "recovery", "span_food"]

RECOVERY_STEPS = 50_000
"""The window after a change of the food's rooms whose food measures recovery, steps."""


@dataclass(frozen=True)
class Span:
    """One phase of a schedule as a run lived it: steps ``start`` (exclusive) to ``end``."""

    phase: int
    """Index into ``FoodSpec.phases``."""
    rooms: tuple[str, ...]
    start: int
    end: int

    @property
    def label(self) -> str:
        """``AB, 250k–500k``: the phase's rooms and steps."""
        rooms = (
            "".join(self.rooms) if all(len(r) == 1 for r in self.rooms) else "+".join(self.rooms)
        )
        return f"{rooms}, {_k(self.start)}–{_k(self.end)}"


def _k(steps: int) -> str:
    if steps and steps % 1_000_000 == 0:
        return f"{steps // 1_000_000:,}M"
    return f"{steps // 1000:,}k" if steps and steps % 1000 == 0 else f"{steps:,}"


def phase_spans(scenario: Scenario, steps: int) -> list[Span]:
    """The phases a ``steps``-step run lives through, cycling (none for food that stays)."""
    phases, spans, start, k = scenario.food.phases, [], 0, 0
    while phases and start < steps:
        p = phases[k % len(phases)]
        spans.append(Span(k % len(phases), p.rooms, start, min(start + p.steps, steps)))
        start += p.steps
        k += 1
    return spans


def span_food(runs: list[RunResult], span: Span) -> np.ndarray:
    """Each run's food in ``span``.

    Raises:
        ValueError: where the span's ends are not points of the runs' curves.
    """
    return np.array([r.food_between(span.start, span.end) for r in runs])


def recovery(runs: list[RunResult], spans: list[Span], window: int = RECOVERY_STEPS) -> np.ndarray:
    """Each run's mean food in the first ``window`` steps of each phase after the first (the
    phases at least ``window`` long); empty without such a phase.

    Raises:
        ValueError: where a window's ends are not points of the runs' curves.
    """
    after = [s for s in spans[1:] if s.end - s.start >= window]
    if not after:
        return np.array([])
    food = [[r.food_between(s.start, s.start + window) for s in after] for r in runs]
    return np.mean(np.array(food), axis=1)
