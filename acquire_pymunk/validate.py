"""Validation of the Pymunk backend against the analytic dynamics.

Both backends are driven with the same random actions from the same states. At every step the
comparison records the largest position, heading, speed and sonar deviation, and whether the two made
the same collide / don't-collide decision. After a mismatch the Pymunk simulator is put back on the
analytic state, so each mismatch is counted once, not for every step that follows it.

>>> r = compare_backends("two_rooms", rollouts=2, steps=300, seed=1)
>>> r.mismatches, r.max_position_deviation, r.ok
(0, 0.0, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from acquire_pymunk.backends import Backend, Simulator, make_simulator, start_state
from acquire_pymunk.dynamics import TWO_PI, RobotState
from acquire_pymunk.scenario import Scenario, load_scenario

__all__ = [
    "POSITION_TOLERANCE",
    "SONAR_TOLERANCE",
    "ValidationReport",
    "compare_backends",
    "compare_food",
    "random_free_state",
    "validation_action_probabilities",
]

POSITION_TOLERANCE = 1e-12
"""Largest position, heading or speed deviation accepted between the backends (they are exact)."""
SONAR_TOLERANCE = 1e-9
"""Largest sonar deviation accepted (two ray-intersection formulas, so not bit-identical)."""


@dataclass(frozen=True)
class ValidationReport:
    """What :func:`compare_backends` measured on one scenario."""

    scenario: str
    rollouts: int
    steps: int
    collisions: int
    """Steps on which the analytic backend collided."""
    mismatches: int
    """Steps on which the backends disagreed whether the robot collided."""
    max_position_deviation: float
    max_heading_deviation: float
    max_speed_deviation: float
    max_sonar_deviation: float
    food_mismatches: int | None = None
    """Steps on which the two backends' tasks disagreed on the reward, the food's position or
    its phase, over the scenario's food schedule shortened to fit the rollout (None: the food
    does not move)."""

    @property
    def ok(self) -> bool:
        """No mismatch and every deviation within its tolerance."""
        return (
            self.mismatches == 0
            and not self.food_mismatches
            and self.max_position_deviation <= POSITION_TOLERANCE
            and self.max_heading_deviation <= POSITION_TOLERANCE
            and self.max_speed_deviation <= POSITION_TOLERANCE
            and self.max_sonar_deviation <= SONAR_TOLERANCE
        )

    def row(self) -> str:
        """One line of the ``acquire-pymunk validate`` table."""
        return (
            f"{self.scenario:<18} {self.rollouts:>3} x {self.steps:<6} {self.collisions:>9} "
            f"{self.mismatches:>10} {self.max_position_deviation:>10.3g} "
            f"{self.max_heading_deviation:>10.3g} {self.max_sonar_deviation:>10.3g} "
            f"{'-' if self.food_mismatches is None else self.food_mismatches:>6}  "
            f"{'ok' if self.ok else 'FAIL'}"
        )

    @staticmethod
    def header() -> str:
        """Column titles for :meth:`row`."""
        return (
            f"{'scenario':<18} {'rollouts':<12} {'collisions':>9} {'mismatches':>10} "
            f"{'max |dpos|':>10} {'max |dhead|':>10} {'max |dsonar|':>10} {'food':>6}"
        )


def validation_action_probabilities(n_actions: int, n_linear: int) -> np.ndarray:
    """Action distribution of the rollouts: uniform, with forward accelerations three times as likely.

    Uniform actions leave the robot crawling (the mean acceleration is zero and speed is clipped at
    0), so it rarely reaches a wall; the bias makes it roam and collide often.
    """
    w = np.ones(n_actions)
    forward = range(1 + n_linear // 2, 1 + n_linear)  # the positive half of the linear set
    w[list(forward)] = 3.0
    return w / w.sum()


def random_free_state(scenario: Scenario, rng: np.random.Generator) -> RobotState:
    """A uniformly drawn pose at rest in a random room, clear of every wall."""
    r = scenario.robot.radius
    for _ in range(10_000):
        room = scenario.rooms[int(rng.integers(len(scenario.rooms)))]
        x = rng.uniform(room.min[0] + r, room.max[0] - r)
        y = rng.uniform(room.min[1] + r, room.max[1] - r)
        if scenario.clearance(x, y) >= r and scenario.inside(x, y):
            return RobotState(float(x), float(y), float(rng.uniform(0.0, TWO_PI)), 0.0, 0.0)
    raise RuntimeError(f"no free pose found in scenario {scenario.name!r}")  # pragma: no cover


def _angle_gap(a: float, b: float) -> float:
    d = abs(a - b) % TWO_PI
    return min(d, TWO_PI - d)


def compare_backends(
    scenario: Scenario | str,
    rollouts: int = 20,
    steps: int = 5000,
    seed: int = 0,
    *,
    sonar_every: int = 1,
) -> ValidationReport:
    """Drive both backends with the same actions and measure how far apart they get.

    Rollout 0 starts at the scenario's start pose; the others at random free poses. Each rollout has
    its own stream spawned from ``numpy.random.SeedSequence(seed)``.

    Args:
        scenario: a scenario or the name/path of one.
        rollouts: number of independent rollouts.
        steps: steps per rollout.
        seed: root seed.
        sonar_every: compare the sonar readings every this many steps.
    """
    scenario = load_scenario(scenario)
    reference: Simulator = make_simulator(scenario, Backend.ANALYTIC)
    pymunk_sim: Simulator = make_simulator(scenario, Backend.PYMUNK)
    dyn = scenario.dynamics
    probs = validation_action_probabilities(dyn.n_actions, len(dyn.linear_accelerations))
    bearings = np.array(scenario.sensors.sonar_bearings)
    sonar_range = scenario.sensors.sonar_range
    collisions = mismatches = 0
    dpos = dhead = dspeed = dsonar = 0.0
    ra, rp = np.empty(len(bearings)), np.empty(len(bearings))
    for k, child in enumerate(np.random.SeedSequence(seed).spawn(rollouts)):
        rng = np.random.default_rng(child)
        state = start_state(scenario) if k == 0 else random_free_state(scenario, rng)
        reference.reset(state)
        pymunk_sim.reset(state)
        actions = rng.choice(dyn.n_actions, size=steps, p=probs)
        for t, action in enumerate(actions.tolist()):
            hit_a = reference.step(action)
            hit_p = pymunk_sim.step(action)
            collisions += hit_a
            sa, sp = reference.state, pymunk_sim.state
            if hit_a != hit_p:
                mismatches += 1
                pymunk_sim.reset(sa)
                continue
            dpos = max(dpos, abs(sa.x - sp.x), abs(sa.y - sp.y))
            dhead = max(dhead, _angle_gap(sa.theta, sp.theta))
            dspeed = max(dspeed, abs(sa.v - sp.v), abs(sa.omega - sp.omega))
            if t % sonar_every == 0:
                angles = bearings + sa.theta
                reference.cast_rays(angles, sonar_range, ra)
                pymunk_sim.cast_rays(angles, sonar_range, rp)
                dsonar = max(dsonar, float(np.max(np.abs(ra - rp))))
    return ValidationReport(
        scenario=scenario.name,
        rollouts=rollouts,
        steps=steps,
        collisions=collisions,
        mismatches=mismatches,
        max_position_deviation=dpos,
        max_heading_deviation=dhead,
        max_speed_deviation=dspeed,
        max_sonar_deviation=dsonar if math.isfinite(dsonar) else math.inf,
        food_mismatches=compare_food(scenario, steps, seed) if scenario.food.moving else None,
    )


def compare_food(scenario: Scenario | str, steps: int = 5000, seed: int = 0) -> int:
    """Steps on which the two backends' tasks disagree on the reward, the food or its phase.

    One rollout from the start pose, both tasks drawing respawns from generators of the same
    seed; the food's phases are shortened to ``steps // (2 * phases)`` steps (one at least) so
    that the schedule cycles twice within the rollout.
    """
    from dataclasses import replace

    from acquire_pymunk.task import ForagingTask

    scenario = load_scenario(scenario)
    phases = scenario.food.phases
    if phases:
        length = max(1, steps // (2 * len(phases)))
        short = tuple(replace(p, steps=length) for p in phases)
        scenario = replace(scenario, food=replace(scenario.food, phases=short))
    dyn = scenario.dynamics
    probs = validation_action_probabilities(dyn.n_actions, len(dyn.linear_accelerations))
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    tasks = [ForagingTask(make_simulator(scenario, b)) for b in (Backend.ANALYTIC, Backend.PYMUNK)]
    for task in tasks:
        task.reset(np.random.default_rng(np.random.SeedSequence(seed)))
    mismatches = 0
    for action in rng.choice(dyn.n_actions, size=steps, p=probs).tolist():
        a, p = (task.step(action) for task in tasks)
        if a != p or tasks[0].food != tasks[1].food or tasks[0].phase != tasks[1].phase:
            mismatches += 1
    return mismatches
