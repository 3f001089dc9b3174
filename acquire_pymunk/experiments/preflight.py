"""What is checked before an experiment folder is written: every agent kind builds in the world,
and every source of carried macros (``--init-from``) exists, loads and carries into each kind."""

from __future__ import annotations

from pathlib import Path

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.experiments.config import INIT_DIR, ExperimentConfig
from acquire_pymunk.experiments.results import run_name
from acquire_pymunk.scenario import Scenario

__all__ = ["check_agents", "init_sources"]


def init_sources(config: ExperimentConfig, out: Path, scenario: Scenario) -> dict[str, Path]:
    """The agent file each run starts from (by run name), when ``init_from`` lies outside the
    folder and so is copied in; empty when there is none or the folder has its copies. Every
    source is checked before anything is copied: it exists, is an agent file, and its macros
    carry into a fresh agent of each kind (``transfer.carry_macros``, tried).

    Raises:
        ConfigError: for a kind that takes no macros, a missing or unreadable source, or one
            whose macros do not carry.
    """
    from acquire_pymunk.experiments.folder import agent_path
    from acquire_pymunk.experiments.registry import agent_class

    if not config.init_from:
        return {}
    for kind in config.agents:
        if not agent_class(kind.agent).takes_macros:
            raise ConfigError("--init-from", config.init_from, f"agent {kind.name!r} (class "
                              f"{kind.agent!r}) takes no macros: carry them into a kind of "
                              "acquire or doorway")  # fmt: skip
    if Path(config.init_from).resolve() == (out / INIT_DIR).resolve():
        return {}
    source = Path(config.init_from)
    files = {}
    for kind in config.agents:
        for k in range(config.runs):
            name = run_name(kind.name, k)
            files[name] = (
                agent_path(source, run_name(config.init_agent or kind.name, k))
                if source.is_dir() else source
            )  # fmt: skip
    missing = [str(p) for p in files.values() if not p.is_file()]
    if missing:
        more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
        raise ConfigError("--init-from", missing[0], f"no such file{more}")
    _check_sources(config, files, scenario)
    return files


def check_agents(config: ExperimentConfig, scenario: Scenario) -> None:
    """Every agent kind builds in the world (its tilings fit the sensors, its features are
    there), once, so that a kind that cannot is refused before any run starts."""
    from acquire_pymunk.env import ForagingEnv

    env = ForagingEnv(scenario, backend="analytic")
    for kind in config.agents:
        try:
            kind.build(env)
        except ConfigError as err:
            raise ConfigError("--agent", kind.name, f"cannot run in {scenario.name!r}: "
                              f"{err}") from None  # fmt: skip


def _check_sources(config: ExperimentConfig, files: dict[str, Path], scenario: Scenario) -> None:
    """Every source file is an agent whose macros carry into each kind (one trial each)."""
    from acquire_pymunk.env import ForagingEnv
    from acquire_pymunk.saving import load_agent
    from acquire_pymunk.transfer import carry_macros

    env = ForagingEnv(scenario, backend="analytic")
    for path in sorted(set(files.values())):  # one source in memory at a time
        source = load_agent(path)
        for kind in config.agents:
            if path not in {files[run_name(kind.name, k)] for k in range(config.runs)}:
                continue
            try:
                carry_macros(source, kind.build(env))
            except ConfigError as err:
                raise ConfigError("--init-from", str(path), f"cannot start {kind.name!r}: "
                                  f"{err}") from None  # fmt: skip
