"""``tune``: every learner gets the same tuning budget, chosen on pilot seeds (the fair protocol).

A tuning is a declared space (``KEY=V1,V2,…`` for any key ``--set`` accepts, for the agent's
class), a pilot experiment (runs × steps on a root seed of its own) and a score (total food at a
checkpoint). Every point of the space is a trial: an experiment folder of its own,
``DIR/trials/p<index>/``, run through the same executors as ``run`` (so a killed tuning resumes
where it stopped, and a trial's runs are those a ``run`` of its values gives). Optuna keeps the
trials (``DIR/study.db``, SQLite) and, with ``sampler = "tpe"``, chooses the points. Then::

    DIR/trials.csv    one row per trial: its values, its score and CI, its food at each checkpoint
    DIR/tuned.toml    the best trial as a complete agent file, named ``<agent>-tuned``

A declared grid is run point by point in its declared order (each enqueued to Optuna, then asked
and told): Optuna's ``GridSampler`` counts an interrupted or failed point as visited, so a
resumed grid would skip it, and it visits the points in a random order. The best trial is the
highest score, the first in the grid on a tie, so the same tuning always gives the same
``tuned.toml``.
"""

from __future__ import annotations

import csv
import io
import itertools
import logging
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from acquire_pymunk._checks import check_choice, check_integer
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments.config import MAX_SEED, MAX_STEPS, ExperimentConfig, with_overrides
from acquire_pymunk.experiments.registry import AgentKind

__all__ = ["Sampler", "Trial", "TuneSpec", "parse_space", "tune"]

log = logging.getLogger("acquire_pymunk")

Sampler = Literal["grid", "tpe"]
"""How the points are chosen: every point of the declared grid, or Optuna's TPE among them."""
TRIALS_FILE, TUNED_FILE, STUDY_DB = "trials.csv", "tuned.toml", "study.db"
MAX_POINTS = 10_000
"""The most points a declared space may hold."""


def parse_space(items: list[str]) -> tuple[tuple[str, tuple[str, ...]], ...]:
    """``KEY=V1,V2,…`` items as ``((key, (v1, v2, …)), …)``, in the order given.

    Raises:
        ConfigError: for a malformed item, an empty or repeated value list, or a key twice.
    """
    out: dict[str, tuple[str, ...]] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key, values = key.strip(), tuple(v.strip() for v in text.split(","))
        if not sep or not key or not all(values):
            raise ConfigError("--space", item, "must be KEY=V1,V2,… (values separated by commas)")
        if key in out:
            raise ConfigError(f"--space {key}", text, "is given twice; give each key once")
        if len(set(values)) != len(values):
            raise ConfigError(f"--space {key}", text, "lists a value twice")
        out[key] = values
    if not out:
        raise ConfigError("--space", items, "declare at least one KEY=V1,V2,…")
    return tuple(out.items())


@dataclass(frozen=True)
class TuneSpec:
    """A tuning: the agent, its world and pilot experiment, the space and the score."""

    agent: str
    """A registered kind, or an agent file."""
    space: tuple[tuple[str, tuple[str, ...]], ...]
    """``((key, values), …)``: the grid is their product, the first key outermost."""
    scenario: str = "two_rooms"
    runs: int = 5
    """Pilot runs per trial."""
    steps: int = 300_000
    """Steps per pilot run."""
    seed: int = 1
    """The pilot root seed (no study reports on it)."""
    at: tuple[int, ...] = ()
    """Checkpoints (steps) reported for every trial, besides ``steps``."""
    score: int = 0
    """The checkpoint the trials are scored at: total food there, the mean over the runs
    (0: ``steps``)."""
    sampler: Sampler = "grid"
    trials: int = 0
    """With ``tpe``: how many trials (0: as many as the grid has points)."""
    backend: str = "pymunk"
    init_from: str = ""
    """Trained agents whose macros every run carries, as ``run --init-from``."""
    init_agent: str = ""
    """With a folder ``init_from``: the agent whose runs' macros are carried."""
    kind: AgentKind = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name, hi in (("runs", 10_000), ("steps", MAX_STEPS), ("trials", MAX_POINTS)):
            check_integer(name, getattr(self, name), 0 if name == "trials" else 1, hi)
        check_integer("seed", self.seed, 0, MAX_SEED)
        check_choice("sampler", self.sampler, Sampler)
        object.__setattr__(self, "at", tuple(sorted(set(self.at))))
        for point in (*self.at, self.score):
            check_integer("at", point, 0, self.steps)
        if self.score and self.score not in (*self.at, self.steps):
            object.__setattr__(self, "at", tuple(sorted({*self.at, self.score})))
        if math.prod(len(v) for _, v in self.space) > MAX_POINTS:
            raise ConfigError("--space", dict(self.space), f"holds more than {MAX_POINTS} points")
        base = self.experiment()
        for values in self.points():  # every point is an agent this package can build
            self._kind_at(base, values)
        object.__setattr__(self, "kind", base.agents[0])

    @property
    def score_at(self) -> int:
        """The checkpoint the score is read at."""
        return self.score or self.steps

    @property
    def checkpoints(self) -> tuple[int, ...]:
        """Every checkpoint reported, ``steps`` last."""
        return tuple(sorted({*self.at, self.steps}))

    def experiment(self, agents: tuple = ()) -> ExperimentConfig:
        """The pilot experiment of one trial (the agent as given, before its values)."""
        stride = math.gcd(*self.checkpoints)
        return ExperimentConfig(
            scenario=self.scenario, backend=self.backend, agents=agents or (self.agent,),
            runs=self.runs, steps=self.steps, seed=self.seed, curve_stride=stride,
            init_from=self.init_from, init_agent=self.init_agent,
        )  # fmt: skip

    def points(self) -> list[tuple[str, ...]]:
        """Every point of the grid, in its order (the first key outermost)."""
        return list(itertools.product(*(values for _, values in self.space)))

    def keys(self) -> tuple[str, ...]:
        return tuple(k for k, _ in self.space)

    def _kind_at(self, base: ExperimentConfig, values: tuple[str, ...]) -> AgentKind:
        items = [f"{k}={v}" for k, v in zip(self.keys(), values, strict=True)]
        try:
            return with_overrides(base, items).agents[0]
        except ConfigError as err:
            field = err.field.replace("--set", "--space")
            raise ConfigError(field, err.value, err.problem) from None

    def kind_at(self, values: tuple[str, ...]) -> AgentKind:
        """The agent of one point."""
        return self._kind_at(self.experiment(), values)


@dataclass(frozen=True)
class Trial:
    """One point's pilot experiment, scored."""

    point: int
    """Its index in the grid."""
    values: tuple[str, ...]
    score: float
    ci: tuple[float, float]
    food: dict[int, float]
    """Mean food at every checkpoint."""


def tune(
    spec: TuneSpec, out_dir: str | Path, executor: Any = None,
    progress: Callable[[str], None] | None = None,
) -> list[Trial]:  # fmt: skip
    """Run every trial of ``spec`` not yet in ``out_dir`` (see the module); return all, in the
    grid's order, and write ``trials.csv`` and ``tuned.toml``."""
    import optuna

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(
        study_name="tune", storage=f"sqlite:///{out / STUDY_DB}", load_if_exists=True,
        direction="maximize", sampler=optuna.samplers.TPESampler(seed=spec.seed),
    )  # fmt: skip
    _same_tuning(study, spec, out)
    _fail_stale(study)
    done = {t.user_attrs["point"]: t for t in study.trials if t.state.name == "COMPLETE"}
    points, say = spec.points(), progress or log.info
    todo = _todo(spec, study, points, done)
    for i, n in enumerate(todo, 1):
        if n in done:
            continue
        values = points[n]
        if spec.sampler == "grid":
            study.enqueue_trial(dict(zip(spec.keys(), values, strict=True)))
        trial = study.ask()
        if spec.sampler == "tpe":
            values = tuple(trial.suggest_categorical(k, list(v)) for k, v in spec.space)
            n = points.index(values)
        else:
            for k, v in spec.space:
                trial.suggest_categorical(k, list(v))
        trial.set_user_attr("point", n)
        result = _run_trial(spec, out, n, values, executor)
        study.tell(trial, result.score)
        done[n] = study.trials[trial.number]
        say(f"trial {i}/{len(todo)} (p{n:03d}: {_shown(spec, values)}): "
            f"{result.score:,.1f} food at {spec.score_at:,} [{result.ci[0]:,.1f}, "
            f"{result.ci[1]:,.1f}]")  # fmt: skip
    trials = [_finished_trial(spec, out, n, points[n], executor) for n in sorted(done)]
    _write(spec, out, trials)
    return trials


def _describe(spec: TuneSpec) -> str:
    """What makes two tunings the same (their trials' folders and scores)."""
    keep = ("agent", "space", "scenario", "runs", "steps", "seed", "at", "score", "sampler",
            "trials", "backend", "init_agent")  # fmt: skip
    return repr({k: getattr(spec, k) for k in keep} | {"kind": repr(spec.kind)})


def _comparable(described: str) -> str:
    """A tuning's description without the keys that left the package at their only value, or
    came into it at their value from before (``agent_file.RETIRED``, ``ADDED``): a tuning
    written before either is the same tuning."""
    from acquire_pymunk.experiments.agent_file import ADDED, RETIRED

    for (_, key), only in (*RETIRED.items(), *ADDED.items()):
        if isinstance(only, dict):  # a retired table: its dataclass's repr, fields in order
            fields = ", ".join(f"{k}={v!r}" for k, v in only.items())
            described = re.sub(rf", {key}=\w+\({re.escape(fields)}\)", "", described)
            continue
        for shown in {repr(only), repr(only).replace("'", "\\'")}:  # the kind's repr, quoted
            described = described.replace(f", {key}={shown}", "")
    return described


def _same_tuning(study: Any, spec: TuneSpec, out: Path) -> None:
    """A folder holds one tuning: a resumed one must be the same."""
    old = study.user_attrs.get("tuning")
    if old is None:
        study.set_user_attr("tuning", _describe(spec))
    elif _comparable(old) != _comparable(_describe(spec)):
        raise ConfigError("--out", str(out), "holds another tuning (agent, space, runs, steps, "
                          "seed or score differ); use another --out")  # fmt: skip


def _finished_trial(spec: TuneSpec, out: Path, n: int, values: tuple, executor) -> Trial:
    """A finished trial's result, its folder run again where it was removed or is short."""
    try:
        return _read_trial(spec, out, n, values)
    except ConfigError:
        return _run_trial(spec, out, n, values, executor)


def _todo(spec: TuneSpec, study: Any, points: list, done: dict) -> list[int]:
    """The points to try: the grid's, in order; with TPE, as many more as its trials ask for
    (their points are chosen when they start: placeholders here)."""
    if spec.sampler == "grid":
        return list(range(len(points)))
    total = spec.trials or len(points)
    return [-1 - i for i in range(max(0, total - len(done)))]


def _fail_stale(study: Any) -> None:
    """Trials left running by a killed tuning: failed (their folders resume when asked again)."""
    import optuna

    for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study.tell(t.number, state=optuna.trial.TrialState.FAIL)


def _shown(spec: TuneSpec, values: tuple[str, ...]) -> str:
    return ", ".join(f"{k}={v}" for k, v in zip(spec.keys(), values, strict=True))


def _trial_dir(out: Path, n: int) -> Path:
    return out / "trials" / f"p{n:03d}"


def _run_trial(spec: TuneSpec, out: Path, n: int, values: tuple[str, ...], executor) -> Trial:
    from acquire_pymunk.experiments.runner import run_experiment

    kind = spec.kind_at(values)
    run_experiment(spec.experiment((kind,)), _trial_dir(out, n), executor)
    return _read_trial(spec, out, n, values)


def _read_trial(spec: TuneSpec, out: Path, n: int, values: tuple[str, ...]) -> Trial:
    from acquire_pymunk.experiments.runner import load_results
    from acquire_pymunk.experiments.stats import mean_ci

    runs = sorted(load_results(_trial_dir(out, n)), key=lambda r: r.run)
    if len(runs) != spec.runs:
        raise ConfigError("tune", str(_trial_dir(out, n)), f"holds {len(runs)} of its "
                          f"{spec.runs} runs: run the tuning again to finish it")  # fmt: skip
    food = {at: np.array([r.food_at(at) for r in runs]) for at in spec.checkpoints}
    x = food[spec.score_at]
    ci = mean_ci(x, np.random.SeedSequence(spec.seed, spawn_key=(0x7475, n)))
    return Trial(n, values, float(x.mean()), ci, {at: float(v.mean()) for at, v in food.items()})


def best(trials: list[Trial]) -> Trial:
    """The highest score, the first point of the grid on a tie."""
    return max(trials, key=lambda t: (t.score, -t.point))


def _write(spec: TuneSpec, out: Path, trials: list[Trial]) -> None:
    from acquire_pymunk.experiments.agent_file import agent_file_text
    from acquire_pymunk.experiments.results import write_text_atomic

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["point", *spec.keys(), "score", "ci_low", "ci_high",
                *(f"food_at_{at}" for at in spec.checkpoints)])  # fmt: skip
    for t in trials:
        w.writerow([t.point, *t.values, f"{t.score:.3f}", f"{t.ci[0]:.3f}", f"{t.ci[1]:.3f}",
                    *(f"{t.food[at]:.3f}" for at in spec.checkpoints)])  # fmt: skip
    write_text_atomic(out / TRIALS_FILE, buf.getvalue())
    top = best(trials)
    base = spec.kind_at(top.values)
    tuned = replace(
        base, name=f"{spec.kind.name}-tuned",
        description=(
            f"{spec.kind.description or spec.kind.name}, tuned in {spec.scenario} over "
            f"{_shown_space(spec)} ({len(trials)} trials of {spec.runs} runs × {spec.steps:,} "
            f"steps, pilot root seed {spec.seed}): {_shown(spec, top.values)}, "
            f"{top.score:,.1f} food at {spec.score_at:,}"
        ),
    )  # fmt: skip
    write_text_atomic(out / TUNED_FILE, agent_file_text(tuned))


def _shown_space(spec: TuneSpec) -> str:
    return "; ".join(f"{k} in {{{', '.join(v)}}}" for k, v in spec.space)
