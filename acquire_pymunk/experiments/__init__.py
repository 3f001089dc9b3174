"""Experiments: configuration and presets, executors (local, Dask), results, Figure 2, the report."""

from acquire_pymunk.experiments.agent_file import agent_file_text, read_agent_file
from acquire_pymunk.experiments.config import (
    PRESETS,
    ExperimentConfig,
    config_from_toml,
    config_to_toml,
    preset,
    with_overrides,
)
from acquire_pymunk.experiments.registry import (
    AGENT_CLASSES,
    AGENT_KINDS,
    AgentClass,
    AgentKind,
    AgentRole,
    agent_class,
    agent_kind,
    register_agent,
    register_agent_class,
)
from acquire_pymunk.experiments.results import RunResult, summary_dict
from acquire_pymunk.experiments.runfile import load_run, save_run
from acquire_pymunk.experiments.runner import (
    DaskExecutor,
    Executor,
    LocalExecutor,
    execute_run,
    load_results,
    run_experiment,
    run_seed,
)

__all__ = [
    "AGENT_CLASSES",
    "AGENT_KINDS",
    "PRESETS",
    "AgentClass",
    "AgentKind",
    "AgentRole",
    "DaskExecutor",
    "Executor",
    "ExperimentConfig",
    "LocalExecutor",
    "RunResult",
    "agent_class",
    "agent_file_text",
    "agent_kind",
    "config_from_toml",
    "config_to_toml",
    "execute_run",
    "load_results",
    "load_run",
    "preset",
    "read_agent_file",
    "register_agent",
    "register_agent_class",
    "run_experiment",
    "run_seed",
    "save_run",
    "summary_dict",
    "with_overrides",
]
