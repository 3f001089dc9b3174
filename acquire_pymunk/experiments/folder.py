"""The experiment folder: what it holds and the rules for reusing one.

::

    DIR/config.toml        the resolved configuration; its ``scenario`` is "scenario.toml"
    DIR/scenario.toml      the resolved world, used by every later run and plot of DIR
    DIR/provenance.json    package, commit, dependency versions, platform, command line
    DIR/runs/<agent>-<k>.npz
    DIR/runs/corrupt/      damaged run files, set aside by a later run (which redoes them)

A folder is self-contained: ``plot`` reads the world from ``DIR/scenario.toml``, so it works from
any directory and after the original scenario file was edited or deleted. Running into a folder
again continues it when the experiment is the same (the world compared by content, not by the name
or path it was given as); other agents extend it; anything else is refused unless ``force``.
"""

from __future__ import annotations

import logging
import shutil
from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments.config import (
    INIT_DIR,
    SCENARIO_FILE,
    ExperimentConfig,
    config_from_toml,
    config_to_toml,
)
from acquire_pymunk.experiments.preflight import check_agents, init_sources
from acquire_pymunk.experiments.provenance import provenance_record, read_provenance
from acquire_pymunk.experiments.results import (
    RunResult,
    run_name,
    write_bytes_atomic,
    write_json_atomic,
    write_text_atomic,
)
from acquire_pymunk.experiments.runfile import DamagedRun, load_run
from acquire_pymunk.experiments.writer import (
    LOCK_FILE,
    check_out_dir,
    make_folder,
    writer_lock,
    writer_of,
)
from acquire_pymunk.scenario import Scenario, load_scenario, scenario_to_toml

__all__ = [
    "AGENTS_DIR",
    "CONFIG_FILE",
    "CORRUPT_DIR",
    "LOCK_FILE",
    "PROVENANCE_FILE",
    "SCENARIO_FILE",
    "Folder",
    "RunScan",
    "agent_path",
    "check_out_dir",
    "open_folder",
    "prepare_folder",
    "read_runs",
    "scan_runs",
    "set_aside_damaged_agents",
    "writer_lock",
    "writer_of",
]

log = logging.getLogger("acquire_pymunk")

CONFIG_FILE = "config.toml"
PROVENANCE_FILE = "provenance.json"
CORRUPT_DIR = "corrupt"
"""Damaged run files are moved to ``DIR/runs/corrupt/`` (and the runs redone)."""


@dataclass(frozen=True)
class Folder:
    """An experiment folder as read back: its config, its world, and where things live."""

    path: Path
    config: ExperimentConfig
    scenario: Scenario

    @property
    def runs_dir(self) -> Path:
        """``DIR/runs``."""
        return self.path / "runs"


def open_folder(out_dir: str | Path) -> Folder:
    """Read an existing experiment folder (its config and world).

    Raises:
        ConfigError: if ``out_dir`` holds no experiment or its files are invalid.
    """
    out = Path(out_dir)
    cfg = out / CONFIG_FILE
    if not cfg.is_file():
        raise ConfigError("DIR", str(out), f"is not an experiment folder (no {CONFIG_FILE})")
    _refuse_links(out)
    config = config_from_toml(cfg)  # its world: the folder's own scenario.toml, nothing else
    return Folder(out, config, load_scenario(out / SCENARIO_FILE))


_SUBFOLDERS = ("runs", f"runs/{CORRUPT_DIR}", "agents", f"agents/{CORRUPT_DIR}", INIT_DIR)
"""The folders inside an experiment folder that runs write and move files in."""
_PRODUCTS = ("summary.json", "runs.csv", "curves.csv", "report.md", "evaluation.csv",
             "fig2_left_subgoals.png", "fig2_right_reward.png")  # fmt: skip
"""What a folder's runs make, besides its runs and agents (``--force`` discards them too)."""


def _refuse_links(out: Path) -> None:
    """A folder's files are its own: none of its folders (``runs/``, ``agents/``, ``init/`` and
    their ``corrupt/``) may be a link, which a run would write or move files through (a file
    that is a link is replaced, never written through: ``write_bytes_atomic``)."""
    for sub in (out / name for name in _SUBFOLDERS):
        if sub.is_symlink():
            raise ConfigError(
                "DIR", str(out), f"{sub} is a symbolic link: a folder's files must be its own"
            )


def _discard(out: Path, keep_init: bool) -> None:
    """``--force``: the whole experiment goes before anything is written (runs, agents, the
    copies of the agents it started from, tables, report and figures); its provenance stays,
    with this run added."""
    log.warning("--force: discarding the experiment in %s", out)
    for name in ("runs", "agents", *(() if keep_init else (INIT_DIR,))):
        shutil.rmtree(out / name, ignore_errors=True)
    for name in _PRODUCTS:
        (out / name).unlink(missing_ok=True)


def _same_experiment(old: ExperimentConfig, new: ExperimentConfig) -> str | None:
    """Why ``new`` is not ``old`` continued (perhaps with more agents), or None if it is: the
    same settings but for the world's name, and the same configuration for every agent in both."""
    if replace(old, agents=new.agents, scenario=new.scenario) != new:
        keys = [f.name for f in fields(new) if f.name not in ("agents", "scenario")
                and getattr(old, f.name) != getattr(new, f.name)]  # fmt: skip
        shown = ", ".join(f"{k} {getattr(old, k)!r} there, {getattr(new, k)!r} here" for k in keys)
        return f"its {CONFIG_FILE} differs: {shown}"
    for kind in new.agents:
        if kind.name in old.names and old.agent(kind.name) != kind:
            return f"its agent {kind.name!r} ran with another configuration ({_kind_diff(old.agent(kind.name), kind)})"
    return None


def _kind_diff(old: Any, new: Any) -> str:
    """The keys in which two agent kinds differ, with both values (the first few)."""
    from acquire_pymunk.experiments.agent_file import kind_to_mapping

    def flat(m: dict, prefix: str = "") -> dict:
        out = {}
        for k, v in m.items():
            out.update(flat(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}": v})
        return out

    a, b = flat(kind_to_mapping(old)), flat(kind_to_mapping(new))
    keys = [k for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
    shown = ", ".join(f"{k} {a.get(k)!r} there, {b.get(k)!r} here" for k in keys[:3])
    return shown + (f" and {len(keys) - 3} more" if len(keys) > 3 else "")


def prepare_folder(
    config: ExperimentConfig,
    out_dir: str | Path,
    *,
    force: bool = False,
    command_line: Sequence[str] | None = None,
) -> Folder:
    """Create or continue the experiment folder for ``config``; return it as stored.

    Writes ``scenario.toml``, ``config.toml`` (the union of the agents, when extending) and a new
    ``provenance.json`` record. Nothing is written when the folder is refused.

    Raises:
        ConfigError: if ``out_dir`` holds a different experiment, or was given another world, and
            ``force`` is false.
    """
    out = Path(out_dir)
    _refuse_links(out)
    scenario = load_scenario(config.scenario)
    check_agents(config, scenario)  # each of these before anything is written
    init = init_sources(config, out, scenario)
    if init:
        config = replace(config, init_from=str(out / INIT_DIR), init_agent="")
    text = scenario_to_toml(scenario)
    stored = config
    cfg_path, world_path = out / CONFIG_FILE, out / SCENARIO_FILE
    has_runs = any((out / "runs").glob("*.npz")) if (out / "runs").is_dir() else False
    if cfg_path.exists() and not has_runs:
        log.info("%s holds no finished run: it is set up afresh", out)
    elif cfg_path.exists():
        old_folder = open_folder(out)
        old, old_world = old_folder.config, scenario_to_toml(old_folder.scenario)
        if old_world != text and not force:
            raise ConfigError(
                "--scenario",
                str(config.scenario),
                f"differs from the world this experiment ran on ({world_path}); "
                "use another --out, or --force to discard its runs and start afresh",
            )
        why = _same_experiment(old, config) if old_world == text else "its world differs"
        if why is None:
            # the same experiment, perhaps with other agents: extend it, keeping every run
            extra = tuple(a for a in config.agents if a.name not in old.names)
            stored = replace(config, agents=old.agents + extra)
        elif not force:
            raise ConfigError(
                "--out",
                str(out),
                f"holds a different experiment ({why}); "
                "use another --out, or --force to discard its runs and start afresh",
            )
        else:
            _discard(out, keep_init=not init and bool(config.init_from))
    if not force:
        _refuse_foreign(scan_runs(out / "runs", stored, scenario))  # before anything is written
    make_folder(out)
    for name, source in init.items():
        (out / INIT_DIR).mkdir(exist_ok=True)
        write_bytes_atomic(out / INIT_DIR / f"{name}.npz", source.read_bytes())
    write_text_atomic(world_path, text)
    stored = replace(stored, scenario=str(world_path))
    write_text_atomic(cfg_path, config_to_toml(stored, scenario_file=SCENARIO_FILE))
    _add_provenance(out / PROVENANCE_FILE, provenance_record(command_line))
    return Folder(out, stored, scenario)


def _add_provenance(path: Path, record: dict[str, Any]) -> None:
    old = read_provenance(path)
    history: list[dict[str, Any]] = []
    if old is not None:
        history = list(old.pop("history", []))
        history.append(old)
    write_json_atomic(path, {**record, "runs_finished": [], "history": history})


def record_finished(out_dir: str | Path, names: Sequence[str]) -> None:
    """List, in the newest provenance record, the runs this invocation finished."""
    path = Path(out_dir) / PROVENANCE_FILE
    data = read_provenance(path)
    if data is None:
        return
    data["runs_finished"] = sorted(set(data.get("runs_finished", [])) | set(names))
    write_json_atomic(path, data)


@dataclass(frozen=True)
class RunScan:
    """What ``DIR/runs`` holds, judged against the experiment's config."""

    runs: dict[str, RunResult]
    """The good runs by name."""
    damaged: list[DamagedRun]
    """Files that cannot be read back whole."""
    foreign: list[tuple[Path, str]]
    """Readable runs that do not belong to this experiment, with the reason."""


def _expected(config: ExperimentConfig, agent: str, k: int) -> str | None:
    """Why run ``agent-k`` does not belong to ``config`` (None if it does)."""
    if agent not in config.names:
        return f"agent {agent!r} is not among this experiment's {list(config.names)}"
    if not 0 <= k < config.runs:
        return f"run index {k} is outside this experiment's {config.runs} runs"
    return None


def scan_runs(runs_dir: Path, config: ExperimentConfig, scenario: Scenario) -> RunScan:
    """Read every ``*.npz`` entry of ``runs_dir`` and sort it into good, damaged and foreign
    (a run whose subgoal histograms do not fit ``scenario``'s grid is damaged)."""
    from acquire_pymunk.discovery.inverse import SubgoalMap
    from acquire_pymunk.experiments.runner import run_seed

    grid = SubgoalMap(scenario)
    good: dict[str, RunResult] = {}
    damaged: list[DamagedRun] = []
    foreign: list[tuple[Path, str]] = []
    for path in sorted(runs_dir.glob("*.npz")) if runs_dir.is_dir() else []:
        try:
            r = load_run(path, (grid.ny, grid.nx))
        except DamagedRun as err:
            damaged.append(err)
            continue
        why = None
        if path.stem != run_name(r.agent, r.run):
            why = f"holds run {run_name(r.agent, r.run)}, not {path.stem}"
        else:
            why = _expected(config, r.agent, r.run)
        if why is None and (r.steps, r.curve_stride) != (config.steps, config.curve_stride):
            why = (
                f"has {r.steps} steps at curve stride {r.curve_stride}; this experiment's "
                f"runs have {config.steps} at {config.curve_stride}"
            )
        if why is None and r.seed != run_seed(config.seed, r.run):
            why = f"has seed {r.seed}, not run {r.run}'s seed from root seed {config.seed}"
        if why is None:
            good[path.stem] = r
        else:
            foreign.append((path, why))
    return RunScan(good, damaged, foreign)


AGENTS_DIR = "agents"
"""``DIR/agents/<agent>-<k>.npz``: each run's trained agent (``run --save-agents``)."""


def agent_path(out_dir: str | Path, name: str) -> Path:
    """Where run ``name``'s trained agent is kept."""
    return Path(out_dir) / AGENTS_DIR / f"{name}.npz"


def set_aside_damaged_agents(folder: Folder) -> set[str]:
    """The runs whose agent file is good; damaged agent files move to ``agents/corrupt/``
    (their runs are redone), and one of another experiment is refused.

    Raises:
        ConfigError: naming an agent file that belongs to another experiment.
    """
    from acquire_pymunk.experiments.runner import run_seed
    from acquire_pymunk.saving import agent_header

    good, config = set(), folder.config
    for path in sorted((folder.path / AGENTS_DIR).glob("*.npz")):
        try:
            meta = agent_header(path).get("meta", {})
        except ConfigError as err:
            _move_aside(path, folder.path / AGENTS_DIR / CORRUPT_DIR, str(err))
            continue
        agent, _, k = path.stem.rpartition("-")
        why = _expected(config, agent, int(k)) if k.isdigit() else "is not named <agent>-<k>"
        if why is None and meta.get("run") != path.stem:
            why = f"holds the agent of run {meta.get('run')!r}"
        if why is None and (meta.get("seed"), meta.get("steps")) != (
            run_seed(config.seed, int(k)), config.steps,
        ):  # fmt: skip
            why = f"was trained with seed {meta.get('seed')} for {meta.get('steps')} steps"
        if why is not None:
            raise ConfigError("", str(path), f"{path}: does not belong to this experiment: "
                              f"{why}; move it away")  # fmt: skip
        good.add(path.stem)
    return good


def _move_aside(path: Path, corrupt: Path, reason: str, what: str = "agent file") -> None:
    corrupt.mkdir(parents=True, exist_ok=True)
    target = corrupt / path.name
    n = 1
    while target.exists() or target.is_symlink():
        target = corrupt / f"{path.stem}.{n}{path.suffix}"
        n += 1
    path.rename(target)
    log.warning("damaged %s %s (%s) moved to %s; the run is redone", what, path, reason, target)


def _refuse_foreign(scan: RunScan) -> None:
    if scan.foreign:
        path, why = scan.foreign[0]
        more = f" (and {len(scan.foreign) - 1} more)" if len(scan.foreign) > 1 else ""
        raise ConfigError(
            "", str(path), f"{path}: does not belong to this experiment: {why}{more}; move it away"
        )


def read_runs(folder: Folder) -> list[RunResult]:
    """The folder's good runs; damaged files are skipped with a warning, foreign ones refused.

    Raises:
        ConfigError: naming a run file that belongs to another experiment.
    """
    scan = scan_runs(folder.runs_dir, folder.config, folder.scenario)
    _refuse_foreign(scan)
    for err in scan.damaged:
        log.warning("skipping damaged run file %s: %s (a new run redoes it)", err.path, err.reason)
    return list(scan.runs.values())


def set_aside_damaged(folder: Folder) -> dict[str, RunResult]:
    """Move damaged run files to ``runs/corrupt/`` (with a warning each); return the good runs.

    Raises:
        ConfigError: naming a run file that belongs to another experiment (nothing is moved).
    """
    scan = scan_runs(folder.runs_dir, folder.config, folder.scenario)
    _refuse_foreign(scan)
    for err in scan.damaged:
        _move_aside(err.path, folder.runs_dir / CORRUPT_DIR, err.reason, "run file")
    return scan.runs
