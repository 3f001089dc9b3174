"""Evaluating an experiment's trained agents (``run --save-agents``): learning off, fresh seeds.

Each saved agent runs ``steps`` steps with nothing learning (greedy, or ε-greedy with
``epsilon``; its macros still run and end; or, with ``learning``, learning on as in training) from a seed of its own, spawned from the experiment's
root seed apart from every training seed, and the scripted forager runs on the same seeds as the
ceiling. The rows go to ``DIR/evaluation.csv``; :func:`evaluation_lines` is the report's section.
"""

from __future__ import annotations

import csv
import logging
import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from acquire_pymunk._checks import check_flag, check_integer, check_number
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments.config import MAX_STEPS
from acquire_pymunk.experiments.folder import AGENTS_DIR, Folder, open_folder
from acquire_pymunk.experiments.results import write_text_atomic

log = logging.getLogger("acquire_pymunk")

__all__ = [
    "EVALUATION_FILE",
    "Evaluation",
    "EvaluationSpec",
    "evaluate_folder",
    "evaluation_lines",
    "read_evaluation",
    "run_evaluation",
]

EVALUATION_FILE = "evaluation.csv"
SCRIPTED = "scripted (ceiling)"
_EVAL_KEY = 7_007
"""The spawn key of evaluation seeds: apart from the runs' (``runner.run_seed``)."""


@dataclass(frozen=True)
class Evaluation:
    """One evaluated agent (a row of ``evaluation.csv``)."""

    agent: str
    run: int
    seed: int
    steps: int
    epsilon: float
    learning: bool
    """Whether the agent went on learning (``evaluate --learning``); off by default."""
    food: int
    food_per_10k: float
    macro_share: float
    """Share of steps whose action a macro chose."""
    macro_runs: int
    macro_successes: int
    """Macro executions started during the evaluation, and those that reached their subgoal."""


@dataclass(frozen=True)
class EvaluationSpec:
    """One evaluation of a study: a folder's saved agents run with learning off (or on), each
    on its evaluation seed (``evaluate``), written to ``evaluation-NAME.csv`` in the folder."""

    name: str
    folder: str
    steps: int = 100_000
    epsilon: float = 0.0
    learning: bool = False

    def __post_init__(self) -> None:
        check_integer("steps", self.steps, 1, MAX_STEPS)
        check_number("epsilon", self.epsilon, 0.0, 1.0)
        check_flag("learning", self.learning)

    @property
    def file(self) -> str:
        return f"evaluation-{self.name}.csv"


def run_evaluation(e: EvaluationSpec, folder: Path, executor=None) -> None:
    """Run an evaluation, unless its file holds it already (the same steps, ε and learning
    for every saved agent: a resumed study evaluates only what is missing or changed)."""
    rows = read_evaluation(folder, e.file)
    agents = len(list((folder / AGENTS_DIR).glob("*.npz")))
    # the scripted ceiling's rows neither learn nor explore: only the agents' rows must match
    learnt = [r for r in rows or [] if r.agent != SCRIPTED]
    if len(learnt) >= agents and all(
        (r.steps, r.epsilon, r.learning) == (e.steps, e.epsilon, e.learning) for r in learnt
    ):
        return
    evaluate_folder(folder, e.steps, e.epsilon, executor, e.learning, file=e.file)


def evaluation_seed(root: int, k: int) -> int:
    """The evaluation seed of run ``k``."""
    child = np.random.SeedSequence(root, spawn_key=(_EVAL_KEY,)).spawn(k + 1)[k]
    return int(child.generate_state(1)[0])


def _evaluate(task: tuple) -> Evaluation:
    """One agent file (or, with ``path`` None, the scripted forager) on its evaluation seed."""
    from acquire_pymunk.env import ForagingEnv
    from acquire_pymunk.experiments.registry import agent_kind
    from acquire_pymunk.learning.run import run_agent
    from acquire_pymunk.saving import load_agent

    path, name, run, seed, scenario, backend, steps, epsilon, learning = task
    env = ForagingEnv(scenario, backend=backend)
    if path is None:
        agent = agent_kind("scripted").build(env)
    else:
        agent = load_agent(path)
        if hasattr(agent, "learning"):
            agent.learning = learning
            agent.set_epsilon(epsilon)
    before = [(m.executions, m.successes) for m in agent.macros]
    rec = run_agent(env, agent, steps, seed)
    runs = sum(m.executions for m in agent.macros) - sum(e for e, _ in before)
    wins = sum(m.successes for m in agent.macros) - sum(s for _, s in before)
    food = int(rec.rewards.sum())
    return Evaluation(
        name, run, seed, steps, epsilon if path is not None else 0.0, learning, food,
        1e4 * food / steps, float((rec.running_macro >= 0).mean()), runs, wins,
    )  # fmt: skip


def evaluate_folder(
    out_dir: str | Path,
    steps: int = 100_000,
    epsilon: float = 0.0,
    executor=None,
    learning: bool = False,
    file: str = EVALUATION_FILE,
) -> list[Evaluation]:
    """Evaluate every saved agent of ``out_dir``; write ``file`` (``evaluation.csv``) in it;
    return the rows.

    Raises:
        ConfigError: for a folder without saved agents.
    """
    from acquire_pymunk.experiments.executors import LocalExecutor

    folder = open_folder(out_dir)
    config = folder.config
    scripted = {kind.name for kind in config.agents if kind.agent == "scripted"}
    tasks, runs = [], set()
    for path, agent, k in _agent_files(folder):
        seed = evaluation_seed(config.seed, k)
        runs.add((k, seed))
        if agent not in scripted:  # a scripted agent learns nothing: it is the ceiling below
            tasks.append(
                (path, agent, k, seed, folder.scenario, config.backend, steps, epsilon, learning)
            )
    for k, seed in sorted(runs):
        tasks.append((None, SCRIPTED, k, seed, folder.scenario, config.backend, steps, 0.0, False))
    executor = executor or LocalExecutor(1)
    rows = sorted(executor.map_unordered(_evaluate, tasks), key=lambda r: (r.agent, r.run))
    _write_csv(folder.path / file, rows)
    return rows


def _agent_files(folder: Folder) -> list[tuple[Path, str, int]]:
    """The folder's saved agents, ``(path, agent, run)``, each the agent of one of its runs.

    Raises:
        ConfigError: for a folder without saved agents, or a file that is not one of its runs'
            (named otherwise, of an agent or a run it does not have).
    """
    paths = sorted((folder.path / AGENTS_DIR).glob("*.npz"))
    if not paths:
        raise ConfigError(
            "DIR", str(folder.path), "has no saved agents (run it with --save-agents)"
        )
    config, out = folder.config, []
    for path in paths:
        agent, _, k = path.stem.rpartition("-")
        if agent not in config.names or not k.isdigit() or not int(k) < config.runs:
            raise ConfigError("", str(path), f"{path}: is not the agent of one of this "
                              f"experiment's runs ({', '.join(config.names)} × {config.runs}); "
                              "move it away")  # fmt: skip
        out.append((path, agent, int(k)))
    return out


def _write_csv(path: Path, rows: list[Evaluation]) -> None:
    import io

    buf = io.StringIO()
    writer = csv.DictWriter(buf, [f.name for f in fields(Evaluation)], lineterminator="\n")
    writer.writeheader()
    writer.writerows(asdict(r) for r in rows)
    write_text_atomic(path, buf.getvalue())


def read_evaluation(out_dir: str | Path, file: str = EVALUATION_FILE) -> list[Evaluation] | None:
    """The rows of ``DIR/evaluation.csv`` (or ``file``), or ``None`` without one, or with one
    that does not read back whole (hand-edited, damaged: a warning says so; ``evaluate``
    writes it again)."""
    path = Path(out_dir) / file
    if not path.is_file():
        return None
    try:
        with path.open(encoding="utf-8", newline="") as f:
            return [_row(row) for row in csv.DictReader(f)]
    except (OSError, ValueError, TypeError, KeyError, csv.Error) as err:
        log.warning("%s is unreadable (%s: %.60s): its table is left out; run evaluate again",
                    path, type(err).__name__, err)  # fmt: skip
        return None


_CONVERT = {
    "str": str,
    "int": int,
    "float": float,
    "bool": {"True": True, "False": False}.__getitem__,
}
_FIELDS = {f.name: f.type for f in fields(Evaluation)}


def _row(row: dict) -> Evaluation:
    """One row of ``evaluation.csv`` (files from before the learning column: off)."""
    row = {"learning": "False"} | row
    if set(row) != set(_FIELDS) or any(v is None for v in row.values()):
        raise ValueError(f"a row with the columns {sorted(map(str, row))[:4]}…")
    values = {k: _CONVERT[_FIELDS[k]](v) for k, v in row.items()}
    numbers = [v for v in values.values() if isinstance(v, float)]
    if not all(math.isfinite(v) for v in numbers) or values["steps"] < 1:
        raise ValueError(f"a row of {values['agent']!r} with numbers out of range")
    return Evaluation(**values)


def evaluation_lines(rows: list[Evaluation], seeds: np.random.SeedSequence) -> list[str]:
    """The report's section: food per 10k steps (95 % CI) per agent, macro use and success."""
    from acquire_pymunk.experiments.stats import mean_ci

    by: dict[str, list[Evaluation]] = {}
    for r in rows:
        by.setdefault(r.agent, []).append(r)
    first = rows[0]
    lines = [
        "## Evaluation of the trained agents",
        "",
        f"{first.steps:,} steps per agent with learning {'on' if first.learning else 'off'} "
        f"(ε = {first.epsilon:g}), each on a "
        "fresh seed; the scripted forager on the same seeds is the ceiling.",
        "",
        "| agent | runs | food / 10k steps: mean [95% CI] | of the ceiling | steps under a macro "
        "| macro success rate |",
        "|---|---|---|---|---|---|",
    ]
    ceiling = np.mean([r.food_per_10k for r in by.get(SCRIPTED, [])] or [np.nan])
    for agent, rs in by.items():
        x = np.array([r.food_per_10k for r in rs])
        lo, hi = mean_ci(x, seeds.spawn(1)[0])
        runs, wins = sum(r.macro_runs for r in rs), sum(r.macro_successes for r in rs)
        share = np.mean([r.macro_share for r in rs])
        rate = f"{wins / runs:.1%}" if runs else "–"
        lines.append(
            f"| {agent} | {len(rs)} | {x.mean():.1f} [{lo:.1f}, {hi:.1f}] | "
            f"{x.mean() / ceiling:.0%} | {share:.2%} | {rate} |"
        )
    return [*lines, ""]
