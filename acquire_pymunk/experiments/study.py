"""Study files: a results page's whole experiment as data, run and turned into its tables.

A study file (TOML) declares the tunings, the experiment folders and the tables a page shows::

    [study]
    name = "fair"
    page = "fair.md"                    # the page it feeds (beside the study file)

    [[tune]]                            # the fair protocol's budget (``tune``)
    name = "primitive-two_rooms"
    agent = "primitive"
    scenario = "two_rooms"
    space = { initial_value = [0.3, 1.0, 3.0], gamma = [0.99, 0.995] }
    runs = 5
    steps = 300000
    seed = 9001
    at = [100000]
    score = 300000

    [[folders]]                         # an experiment, as ``run`` takes it
    name = "two_rooms"
    scenario = "two_rooms"
    agents = ["tuned:primitive-two_rooms", "acquire-progress-meet.toml"]
    runs = 30
    steps = 1000000
    seed = 31337
    set = []                            # ``run --set`` items
    init_from = ""                      # a study folder's name, or a path

    [[tables]]
    name = "two_rooms"
    folders = ["two_rooms"]             # merged: folders run on one root seed pair run by run
    pairs = [["acquire-progress-meet", "primitive-tuned"]]
    at = [100000, 300000, 1000000]
    windows = []                        # [start, end] steps: the food of a window, a row each

    [[tables]]
    name = "chosen"
    tunes = ["primitive-two_rooms"]     # a table of these tunings (as the tuning table)

    [[evaluations]]                     # a folder's saved agents, learning off (``evaluate``)
    name = "greedy"
    folder = "two_rooms"                # a folder of the study with save_agents = true
    steps = 100000
    epsilon = 0.0
    learning = false

An agent is a registered kind, an agent file (relative to the study file) or ``tuned:NAME``,
the ``tuned.toml`` of a tuning of the study. ``study FILE --out DIR`` runs every tuning and
folder (``DIR/tune/NAME``, ``DIR/folders/NAME``; each resumes), then writes ``DIR/tables.md``
and ``DIR/tables/NAME.csv`` (with evaluations, a table ``evaluation``: an agent a row, an
evaluation a column); ``--dry-run`` checks the file and lists what it would run;
``--update PAGE.md`` rewrites, in the page, each table between ``<!-- table:NAME -->`` and
``<!-- /table:NAME -->`` (the rest of the page is left as it is). ``--only TABLE …`` keeps to
those tables and the tunings and folders they need: a long study's part runs, or is tabled,
without the rest (``DIR/tables.md`` stays the whole study's).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from acquire_pymunk._checks import check_text
from acquire_pymunk._toml import parse_toml
from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments.evaluate import EvaluationSpec, run_evaluation
from acquire_pymunk.experiments.pages import study_tables, update_page

__all__ = [
    "Study",
    "count_of",
    "needed_by",
    "read_study",
    "run_study",
    "study_tables",
    "update_page",
]

TUNED = "tuned:"


@dataclass(frozen=True)
class FolderSpec:
    """One experiment folder of a study."""

    name: str
    scenario: str = "two_rooms"
    """A bundled name, or a scenario file (read as the path from the study file's folder)."""
    agents: tuple[str, ...] = ()
    runs: int = 30
    steps: int = 1_000_000
    seed: int = 0
    curve_stride: int = 10_000
    set: tuple[str, ...] = ()
    init_from: str = ""
    init_agent: str = ""
    backend: str = "pymunk"
    save_agents: bool = False
    """Keep every run's trained agent (a folder others carry macros from)."""


@dataclass(frozen=True)
class TableSpec:
    """One table of a study: pairs of agents at checkpoints, over merged folders; or, with
    ``of``, a summary of other tables' folders, one row per pair and a column per table and
    checkpoint (what a README shows)."""

    name: str
    pairs: tuple[tuple[str, str], ...] = ()
    at: tuple[int, ...] = ()
    folders: tuple[str, ...] = ()
    of: tuple[str, ...] = ()
    """Other tables of the study, each a column group (their folders, these pairs)."""
    pool: bool = False
    seed: int = 0
    windows: tuple[tuple[int, int], ...] = ()
    """``[start, end]`` step windows, a row each after the checkpoints: the food of those steps
    (the first 50k steps after the food moved, in a world whose food moves)."""
    tunes: tuple[str, ...] = ()
    """Tunings of the study: a table of them as the tuning table, with no pairs (the tunings
    a page's section chose, tabled with it)."""


@dataclass(frozen=True)
class Study:
    """A study file, read and checked (every agent resolves, every space is valid)."""

    name: str
    page: str
    base: Path
    """The study file's folder (agent files and the page are relative to it)."""
    tunes: tuple[Any, ...]
    """``(name, TuneSpec)`` pairs."""
    folders: tuple[FolderSpec, ...]
    tables: tuple[TableSpec, ...]
    evaluations: tuple[EvaluationSpec, ...] = ()

    def tune(self, name: str) -> Any:
        for n, spec in self.tunes:
            if n == name:
                return spec
        raise ConfigError("tuned", name, f"is no tuning of the study ({self.tune_names})")

    @property
    def tune_names(self) -> list[str]:
        return [n for n, _ in self.tunes]


def _table(data: dict, key: str, where: str) -> list[dict]:
    items = data.get(key, [])
    if not isinstance(items, list) or not all(isinstance(x, dict) for x in items):
        raise ConfigError(key, items, f"{where}: must be [[{key}]] tables")
    return items


def _fields(cls: type, raw: dict, where: str) -> dict:
    known = {f.name for f in fields(cls)}
    unknown = sorted(set(raw) - known)
    if unknown:
        raise ConfigError(f"{where}.{unknown[0]}", raw[unknown[0]], f"unknown key; known: "
                          f"{sorted(known)}")  # fmt: skip
    if "name" not in raw:
        raise ConfigError(f"{where}.name", None, "every entry needs a name")
    check_text(f"{where}.name", raw["name"], empty=False)
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", raw["name"]):
        raise ConfigError(f"{where}.name", raw["name"], "must be letters, digits, '.', '-', '_'")
    return {k: tuple(v) if isinstance(v, list) else v for k, v in raw.items()}


def read_study(path: str | Path) -> Study:
    """Read and check a study file.

    Raises:
        ConfigError: naming the file, the entry and the key.
    """
    path = Path(path)
    try:
        return _read(path)
    except ConfigError as err:  # an agent or scenario file it names: both files are named
        source = f"{path}: {err.source}" if err.source and err.source != str(path) else str(path)
        raise ConfigError(err.field, err.value, err.problem, source) from None
    except (ValueError, OSError) as err:  # unreadable, not UTF-8, not TOML
        raise ConfigError("", str(path), f"not a readable study file: {err}", str(path)) from None


def _read(path: Path) -> Study:
    from acquire_pymunk.experiments.tune import TuneSpec, parse_space

    data = parse_toml(path.read_bytes())
    head = data.get("study")
    if not isinstance(head, dict) or not isinstance(head.get("name"), str):
        raise ConfigError("study", head, "needs a [study] table with a name")
    base = path.parent
    tunes = []
    for i, raw in enumerate(_table(data, "tune", "tune")):
        raw = _fields_tune(raw, f"tune[{i}]")
        space = raw.pop("space")
        items = [f"{k}={','.join(map(str, v))}" for k, v in space.items()]
        agent = _agent_path(raw.pop("agent"), base)
        name = raw.pop("name")
        if "scenario" in raw:
            raw["scenario"] = _scenario(raw["scenario"], base)
        tunes.append((name, TuneSpec(agent, parse_space(items), **raw)))
    folders = tuple(_folder_spec(raw, f"folders[{i}]", base)
                    for i, raw in enumerate(_table(data, "folders", "folders")))  # fmt: skip
    tables = tuple(_table_spec(raw, f"tables[{i}]")
                   for i, raw in enumerate(_table(data, "tables", "tables")))  # fmt: skip
    evaluations = tuple(_evaluation_spec(raw, f"evaluations[{i}]")
                        for i, raw in enumerate(_table(data, "evaluations", "evaluations")))  # fmt: skip
    study = Study(head["name"], str(head.get("page", "")), base, tuple(tunes), folders, tables,
                  evaluations)  # fmt: skip
    _check(study)
    return study


def _folder_spec(raw: dict, where: str, base: Path) -> FolderSpec:
    out = _fields(FolderSpec, raw, where)
    if "scenario" in out:  # a file is the study's, as a tuning's is: resolved once, here
        out["scenario"] = _scenario(out["scenario"], base)
    return FolderSpec(**out)


def _fields_tune(raw: dict, where: str) -> dict:
    known = {"name", "agent", "space", "scenario", "runs", "steps", "seed", "at", "score",
             "sampler", "trials", "backend", "init_from", "init_agent"}  # fmt: skip
    unknown = sorted(set(raw) - known)
    if unknown:
        raise ConfigError(f"{where}.{unknown[0]}", raw[unknown[0]], f"unknown key; known: "
                          f"{sorted(known)}")  # fmt: skip
    for key in ("name", "agent", "space"):
        if key not in raw:
            raise ConfigError(f"{where}.{key}", None, "is needed")
    if not isinstance(raw["space"], dict) or not all(
        isinstance(v, list) for v in raw["space"].values()
    ):
        raise ConfigError(f"{where}.space", raw["space"], "must be { KEY = [V1, V2, …] }")
    return {k: tuple(v) if isinstance(v, list) else v for k, v in raw.items()}


def _table_spec(raw: dict, where: str) -> TableSpec:
    out = _fields(TableSpec, raw, where)
    if "tunes" in out:
        tunes, rest = out["tunes"], sorted(set(out) - {"name", "tunes"})
        if rest or not tunes or not all(isinstance(n, str) for n in tunes):
            raise ConfigError(f"{where}.tunes", tunes, f"must be tunings' names, and the "
                              f"table nothing else (it has {rest})")  # fmt: skip
        return TableSpec(out["name"], tunes=tuple(tunes))
    pairs = out.get("pairs", ())
    if not all(isinstance(p, list | tuple) and len(p) == 2 for p in pairs) or not pairs:
        raise ConfigError(f"{where}.pairs", pairs, 'must be [["B", "A"], …]')
    out["pairs"] = tuple(tuple(p) for p in pairs)
    windows = out.get("windows", ())
    if not all(isinstance(w, list | tuple) and len(w) == 2 and all(
            isinstance(x, int) and not isinstance(x, bool) for x in w) and 0 <= w[0] < w[1]
               for w in windows):  # fmt: skip
        raise ConfigError(f"{where}.windows", list(windows), "must be [[start, end], …] steps, "
                          "0 <= start < end")  # fmt: skip
    out["windows"] = tuple(tuple(w) for w in windows)
    return TableSpec(**out)


def _evaluation_spec(raw: dict, where: str) -> EvaluationSpec:
    out = _fields(EvaluationSpec, raw, where)
    if "folder" not in out:
        raise ConfigError(f"{where}.folder", None, "names the folder whose agents it evaluates")
    try:
        return EvaluationSpec(**out)
    except ConfigError as err:
        raise ConfigError(f"{where}.{err.field}", err.value, err.problem) from None


def _agent_path(agent: str, base: Path) -> str:
    """An agent file relative to the study file; a kind or a ``tuned:`` reference as it is."""
    if isinstance(agent, str) and agent.endswith(".toml") and not agent.startswith(TUNED):
        return str(base / agent)
    return agent


def _check(study: Study) -> None:
    """Every folder's agents resolve (a ``tuned:`` one to its tuning's agent), every table
    names folders of the study, and some order runs everything."""
    names = [f.name for f in study.folders]
    for group, entries in (("tune", study.tune_names), ("folders", names),
                           ("tables", [t.name for t in study.tables])):  # fmt: skip
        if len(set(entries)) != len(entries):
            raise ConfigError(group, entries, "names an entry twice")
    for f in study.folders:
        folder_config(study, f, dry=True)
    for e in study.evaluations:
        saving = [f.name for f in study.folders if f.save_agents]
        if e.folder not in saving:
            raise ConfigError(f"evaluations.{e.name}.folder", e.folder, f"not a folder of the "
                              f"study that saves its agents ({saving})")  # fmt: skip
    if len({e.name for e in study.evaluations}) != len(study.evaluations):
        raise ConfigError("evaluations", [e.name for e in study.evaluations], "names one twice")
    tables = [t.name for t in study.tables]
    for t in study.tables:
        if t.tunes:
            if [n for n in t.tunes if n not in study.tune_names]:
                raise ConfigError(f"tables.{t.name}.tunes", list(t.tunes), f"not tunings of the "
                                  f"study ({study.tune_names})")  # fmt: skip
            continue
        missing = [n for n in t.folders if n not in names]
        if missing or not (t.folders or t.of) or (t.folders and t.of):
            raise ConfigError(f"tables.{t.name}.folders", list(t.folders), f"not folders of the "
                              f"study ({names}), or given beside 'of'")  # fmt: skip
        if [n for n in t.of if n not in tables or n == t.name]:
            raise ConfigError(f"tables.{t.name}.of", list(t.of), f"not other tables ({tables})")
    _order(study)


def folder_config(study: Study, f: FolderSpec, out: Path | None = None, dry: bool = False):
    """The ``ExperimentConfig`` of a study folder (``dry``: a tuned agent is its tuning's agent,
    before the tuning has run)."""
    from dataclasses import replace

    from acquire_pymunk.experiments.config import ExperimentConfig, with_overrides

    agents = []
    for a in f.agents:
        if a.startswith(TUNED):
            spec = study.tune(a[len(TUNED) :])
            agents.append(
                replace(spec.kind, name=f"{spec.kind.name}-tuned")
                if dry
                else str((out or Path()) / "tune" / a[len(TUNED) :] / "tuned.toml")
            )
        else:
            agents.append(_agent_path(a, study.base))
    init = f.init_from
    if init and out is not None and init in [x.name for x in study.folders]:
        init = str(out / "folders" / init)
    config = ExperimentConfig(
        scenario=f.scenario, backend=f.backend, agents=tuple(agents),
        runs=f.runs, steps=f.steps, seed=f.seed, curve_stride=f.curve_stride, init_from=init,
        init_agent=f.init_agent,
    )  # fmt: skip
    return with_overrides(config, list(f.set))


def _scenario(name: str, base: Path) -> str:
    return str(base / name) if isinstance(name, str) and name.endswith(".toml") else name


def count_of(items, noun: str) -> str:
    """``1 table``, ``2 tables``: how many ``items``, the noun in the singular for one."""
    return f"{len(items)} {noun}{'' if len(items) == 1 else 's'}"


def plan(study: Study) -> list[str]:
    """What ``run_study`` would run, a line each."""
    counts = (count_of(study.tunes, "tuning"), count_of(study.folders, "folder"),
              count_of(study.tables, "table"))  # fmt: skip
    lines = [f"study {study.name}: {', '.join(counts)}"]
    for name, spec in study.tunes:
        n = spec.trials or len(spec.points())
        lines.append(f"  tune {name}: {spec.kind.name} in {spec.scenario}, {n} trials × "
                     f"{spec.runs} runs × {spec.steps:,} steps (seed {spec.seed})")  # fmt: skip
    for f in study.folders:
        lines.append(f"  folder {f.name}: {', '.join(f.agents)} in {f.scenario}, {f.runs} runs "
                     f"× {f.steps:,} steps (seed {f.seed})")  # fmt: skip
    for e in study.evaluations:
        lines.append(f"  evaluation {e.name}: {e.folder}'s agents, {e.steps:,} steps, "
                     f"ε = {e.epsilon:g}, learning {'on' if e.learning else 'off'}")  # fmt: skip
    return lines


def run_study(
    study: Study, out_dir: str | Path, executor: Any = None, names: list[str] | None = None
) -> dict[str, list[str]]:
    """Run every tuning and folder, each after what it needs (each resumes), then write the
    tables; the tables' Markdown lines by name (``names``: only what those tables need)."""
    from dataclasses import replace

    from acquire_pymunk.experiments.report import write_report
    from acquire_pymunk.experiments.runner import run_experiment
    from acquire_pymunk.experiments.tune import tune

    out = Path(out_dir)
    if names is not None:
        study = needed_by(study, names)
    folders = {f.name: f for f in study.folders}
    for kind, name in _order(study):
        if kind == "tune":
            spec = study.tune(name)
            if spec.init_from in folders:  # macros carried from a folder of the study
                spec = replace(spec, init_from=str(out / "folders" / spec.init_from))
            tune(spec, out / "tune" / name, executor)
        else:
            folder, f = out / "folders" / name, folders[name]
            run_experiment(folder_config(study, f, out), folder, executor,
                           save_agents=f.save_agents)  # fmt: skip
            write_report(folder)
    for e in study.evaluations:
        run_evaluation(e, out / "folders" / e.folder, executor)
    return study_tables(study, out, names)


def needed_by(study: Study, names: list[str]) -> Study:
    """The part of ``study`` that its tables ``names`` need: those tables and the tables they
    summarise, their folders, and every tuning and folder those run after (``tuning`` and
    ``evaluation`` name the study's tuning and evaluation tables: every tuning, every
    evaluation). A long study's finished part is tabled, or run alone, without the rest.

    Raises:
        ConfigError: for a name that is no table of the study.
    """
    from dataclasses import replace

    known = [t.name for t in study.tables] + ["tuning"] * bool(study.tunes) + [
        "evaluation"] * bool(study.evaluations)  # fmt: skip
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ConfigError("--only", unknown, f"not tables of the study ({known})")
    by_name = {t.name: t for t in study.tables}
    tables = set(names) | {o for n in names if n in by_name for o in by_name[n].of}
    wanted = {("folder", f) for n in tables if n in by_name for f in by_name[n].folders}
    evaluations = study.evaluations if "evaluation" in names else ()
    wanted |= {("folder", e.folder) for e in evaluations}
    wanted |= {("tune", n) for n in study.tune_names} if "tuning" in names else set()
    wanted |= {("tune", n) for t in tables if t in by_name for n in by_name[t].tunes}
    keep = set(_order(study, wanted))
    return replace(
        study, tables=tuple(t for t in study.tables if t.name in tables),
        tunes=tuple((n, s) for n, s in study.tunes if ("tune", n) in keep),
        folders=tuple(f for f in study.folders if ("folder", f.name) in keep),
        evaluations=evaluations,
    )  # fmt: skip


def _order(study: Study, only: set | None = None) -> list[tuple[str, str]]:
    """Tunings and folders in an order that runs each after what it needs (a tuning after the
    folder it carries macros from, a folder after its tunings and the folder it carries from),
    folder by folder as declared, so that each folder is finished as soon as it can be; tunings
    no folder needs come last (``only``: those items and what they need)."""
    names = {f.name: f for f in study.folders}

    def needs(item: tuple[str, str]) -> list[tuple[str, str]]:
        kind, name = item
        if kind == "tune":
            source = study.tune(name).init_from
            return [("folder", source)] if source in names else []
        f = names[name]
        deps = [("tune", a[len(TUNED) :]) for a in f.agents if a.startswith(TUNED)]
        return deps + ([("folder", f.init_from)] if f.init_from in names else [])

    order: list[tuple[str, str]] = []

    def visit(item: tuple[str, str], path: tuple) -> None:
        if item in order:
            return
        if item in path:
            raise ConfigError("study", [n for _, n in (*path, item)], "need each other: no "
                              "order runs them")  # fmt: skip
        for dep in needs(item):
            visit(dep, (*path, item))
        order.append(item)

    for item in [("folder", f.name) for f in study.folders] + [("tune", n) for n in
                                                              study.tune_names]:  # fmt: skip
        if only is None or item in only:
            visit(item, ())
    return order
