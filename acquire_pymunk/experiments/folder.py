"""The experiment folder: what it holds and the rules for reusing one.

::

    DIR/config.toml        the resolved configuration; its ``scenario`` is "scenario.toml"
    DIR/scenario.toml      the resolved world, used by every later run and plot of DIR
    DIR/provenance.json    package, commit, dependency versions, platform, command line
    DIR/runs/<agent>-<k>.npz

A folder is self-contained: ``plot`` reads the world from ``DIR/scenario.toml``, so it works from
any directory and after the original scenario file was edited or deleted. Running into a folder
again continues it when the experiment is the same (the world compared by content, not by the name
or path it was given as); other agents extend it; anything else is refused unless ``force``.
"""

from __future__ import annotations

import logging
import shutil
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments.config import ExperimentConfig, config_from_toml, config_to_toml
from acquire_pymunk.experiments.provenance import provenance_record, read_provenance
from acquire_pymunk.experiments.results import write_json_atomic, write_text_atomic
from acquire_pymunk.scenario import Scenario, load_scenario, scenario_to_toml

__all__ = ["CONFIG_FILE", "PROVENANCE_FILE", "SCENARIO_FILE", "Folder", "open_folder"]

log = logging.getLogger("acquire_pymunk")

CONFIG_FILE = "config.toml"
SCENARIO_FILE = "scenario.toml"
PROVENANCE_FILE = "provenance.json"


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


def _world_text(scenario: Scenario) -> str:
    return scenario_to_toml(scenario)


def open_folder(out_dir: str | Path) -> Folder:
    """Read an existing experiment folder (its config and world).

    Raises:
        ConfigError: if ``out_dir`` holds no experiment or its files are invalid.
    """
    out = Path(out_dir)
    cfg = out / CONFIG_FILE
    if not cfg.is_file():
        raise ConfigError("DIR", str(out), f"is not an experiment folder (no {CONFIG_FILE})")
    config = config_from_toml(cfg)
    world = out / SCENARIO_FILE
    # folders written before scenario.toml existed name their world in config.toml only
    scenario = load_scenario(world if world.is_file() else config.scenario)
    return Folder(out, config, scenario)


def _same_experiment(old: ExperimentConfig, new: ExperimentConfig) -> bool:
    """Equal but for the agent list and how the world was named."""
    return replace(old, agents=new.agents, scenario=new.scenario) == new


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
    scenario = load_scenario(config.scenario)
    text = _world_text(scenario)
    stored = config
    cfg_path, world_path = out / CONFIG_FILE, out / SCENARIO_FILE
    if cfg_path.exists():
        old_folder = open_folder(out)
        old, old_world = old_folder.config, _world_text(old_folder.scenario)
        if old_world != text and not force:
            raise ConfigError(
                "--scenario",
                str(config.scenario),
                f"differs from the world this experiment ran on ({world_path}); "
                "use another --out, or --force to discard its runs and start afresh",
            )
        if old_world == text and _same_experiment(old, config):
            # the same experiment, perhaps with other agents: extend it, keeping every run
            extra = tuple(a for a in config.agents if a not in old.agents)
            stored = replace(config, agents=old.agents + extra)
        elif not force:
            raise ConfigError(
                "--out",
                str(out),
                f"holds a different experiment (its {CONFIG_FILE} differs beyond the agents); "
                "use another --out, or --force to discard its runs and start afresh",
            )
        else:
            log.warning("--force: discarding the runs in %s", out / "runs")
            shutil.rmtree(out / "runs", ignore_errors=True)
    (out / "runs").mkdir(parents=True, exist_ok=True)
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
