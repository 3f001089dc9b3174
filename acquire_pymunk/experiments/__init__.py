"""Experiments: configuration and presets, executors (local, Dask), results, Figure 2, the report."""

from acquire_pymunk.experiments.config import (
    PRESETS,
    ExperimentConfig,
    config_from_toml,
    config_to_toml,
    preset,
    with_overrides,
)
from acquire_pymunk.experiments.registry import (
    AGENT_KINDS,
    AgentRole,
    AgentSpec,
    agent_spec,
    register_agent,
)
from acquire_pymunk.experiments.results import RunResult, load_run, save_run, summary_dict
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
    "AGENT_KINDS",
    "PRESETS",
    "AgentRole",
    "AgentSpec",
    "DaskExecutor",
    "Executor",
    "ExperimentConfig",
    "LocalExecutor",
    "RunResult",
    "agent_spec",
    "config_from_toml",
    "config_to_toml",
    "execute_run",
    "load_results",
    "load_run",
    "preset",
    "register_agent",
    "run_experiment",
    "run_seed",
    "save_run",
    "summary_dict",
    "with_overrides",
]
