"""``acquire-pymunk plot DIR``: Figure 2 and ``report.md`` from an experiment folder."""

from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

import numpy as np

from acquire_pymunk.experiments.config import ExperimentConfig, config_from_toml
from acquire_pymunk.experiments.results import RunResult
from acquire_pymunk.experiments.runner import load_results
from acquire_pymunk.scenario import load_scenario

__all__ = ["command_for", "write_report"]


def command_for(config: ExperimentConfig, out_dir: str | Path) -> str:
    """The ``acquire-pymunk run`` command that reproduces ``config`` exactly."""
    from acquire_pymunk.discovery.filters import DiscoveryConfig
    from acquire_pymunk.learning.agents import LearningConfig

    parts = [
        "acquire-pymunk run",
        f"--scenario {config.scenario}",
        f"--backend {config.backend.value}",
        "--agent " + " ".join(a.value for a in config.agents),
        f"--filter {config.discovery.filter.value}",
        f"--runs {config.runs}",
        f"--steps {config.steps}",
        f"--seed {config.seed}",
        f"--curve-stride {config.curve_stride}",
    ]
    sets = []
    for obj, default in (
        (config.learning, LearningConfig()),
        (config.discovery, DiscoveryConfig()),
    ):
        for f in fields(obj):
            value = getattr(obj, f.name)
            if f.name != "filter" and value != getattr(default, f.name):
                sets.append(f"{f.name}={value}")
    if sets:
        parts.append("--set " + " ".join(sets))
    parts.append(f"--out {out_dir}")
    return " ".join(parts)


def _stats(results: list[RunResult]) -> dict[str, float]:
    totals = np.array([r.total_reward for r in results])
    last = np.array([r.reward_per_10k(0.9) for r in results])
    macros = np.array([len(r.macro_names) for r in results])
    doorway = np.array([bool(r.macro_near_doorway.any()) for r in results])
    return {
        "n": len(results),
        "total_mean": float(totals.mean()),
        "total_std": float(totals.std(ddof=1)) if len(totals) > 1 else 0.0,
        "last_mean": float(last.mean()),
        "last_std": float(last.std(ddof=1)) if len(last) > 1 else 0.0,
        "doorway_fraction": float(doorway.mean()),
        "macros_mean": float(macros.mean()),
    }


def write_report(out_dir: str | Path) -> Path:
    """Write ``fig2_left_subgoals.png``, ``fig2_right_reward.png`` and ``report.md`` into ``out_dir``."""
    from acquire_pymunk.experiments.figures import fig2_left, fig2_right, partition_runs

    out = Path(out_dir)
    config = config_from_toml(out / "config.toml")
    scenario = load_scenario(config.scenario)
    results = load_results(out)
    by_agent: dict[str, list[RunResult]] = {}
    for r in results:
        by_agent.setdefault(r.agent, []).append(r)
    acquire = by_agent.get("acquire", [])
    partition = partition_runs(acquire)
    fig2_left(scenario, acquire).savefig(out / "fig2_left_subgoals.png", dpi=110)
    fig2_right(partition, by_agent).savefig(out / "fig2_right_reward.png", dpi=110)
    expected = config.runs
    lines = [
        f"# acQuire-macros experiment: {scenario.name}, {config.backend.value} backend",
        "",
        "Reproduce with:",
        "",
        "```sh",
        command_for(config, out_dir),
        "```",
        "",
        f"{config.runs} runs x {config.steps:,} steps per agent; filter `{config.filter.value}`; "
        f"root seed {config.seed}. Finished runs: "
        + ", ".join(f"{a} {len(rs)}/{expected}" for a, rs in sorted(by_agent.items()))
        + ".",
        "",
        "| agent | runs | total reward (mean ± std) | reward / 10k steps, last 10% | "
        "runs with a doorway macro | macros / run |",
        "|---|---|---|---|---|---|",
    ]
    for agent, rs in sorted(by_agent.items()):
        st = _stats(rs)
        lines.append(
            f"| {agent} | {st['n']} | {st['total_mean']:,.0f} ± {st['total_std']:,.0f} | "
            f"{st['last_mean']:.1f} ± {st['last_std']:.1f} | {st['doorway_fraction']:.0%} | "
            f"{st['macros_mean']:.1f} |"
        )
    if acquire:
        near = partition.frequent_near_doorway
        lines += [
            "",
            f"acQuire runs with a macro ending in a tile chosen ≥ {partition.threshold} times: "
            f"{len(partition.frequent)} of {len(acquire)}"
            + ("" if math.isnan(near) else f" ({near:.0%} of those macros near a doorway)")
            + ".",
        ]
        for name, group in (("frequent", partition.frequent), ("other", partition.other)):
            if group:
                st = _stats(group)
                lines.append(
                    f"- {name}: total reward {st['total_mean']:,.0f} ± {st['total_std']:,.0f}, "
                    f"last-10% reward/10k {st['last_mean']:.1f}"
                )
    lines += [
        "",
        "## Figure 2",
        "",
        "![subgoal locations](fig2_left_subgoals.png)",
        "",
        "![cumulative reward](fig2_right_reward.png)",
        "",
    ]
    path = out / "report.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path
