"""``acquire-pymunk plot DIR``: Figure 2, ``report.md`` and the tables of an experiment folder.

Everything is read from the folder itself (``config.toml``, ``scenario.toml``, ``runs/``), so it
works from any directory. The statistics are :mod:`acquire_pymunk.experiments.stats`'s, seeded
from the experiment's root seed, so the same folder always gives the same report.
"""

from __future__ import annotations

import itertools
import math
import shlex
from pathlib import Path

import numpy as np

from acquire_pymunk.experiments.config import ExperimentConfig
from acquire_pymunk.experiments.evaluate import evaluation_lines, read_evaluation
from acquire_pymunk.experiments.folder import Folder, open_folder
from acquire_pymunk.experiments.phases import RECOVERY_STEPS, phase_spans, recovery, span_food
from acquire_pymunk.experiments.provenance import read_provenance
from acquire_pymunk.experiments.registry import AgentRole
from acquire_pymunk.experiments.results import (
    RunResult,
    save_figure_atomic,
    write_tables,
    write_text_atomic,
)
from acquire_pymunk.experiments.runner import load_results
from acquire_pymunk.experiments.stats import CONFIDENCE, compare, summarise
from acquire_pymunk.scenario import Scenario

__all__ = ["FIGURES", "command_for", "write_report"]

FIGURES = ("fig2_left_subgoals.png", "fig2_right_reward.png")
"""The figure files of an experiment folder."""

_STATS_KEY = 0x5747  # spawn key that keeps the report's bootstrap streams apart from the runs'


def command_for(out_dir: str | Path) -> str:
    """The ``acquire-pymunk run`` command that reproduces the experiment in ``out_dir`` exactly
    (its ``config.toml`` holds every agent's whole configuration), shell-quoted."""
    out = Path(out_dir)
    return shlex.join(["acquire-pymunk", "run", "--config", str(out / "config.toml"),
                       "--out", str(out)])  # fmt: skip


def _agents_list(config: ExperimentConfig) -> list[str]:
    """One line per agent: its name, class and description."""
    return [f"- `{k.name}` ({k.agent}): {k.description}" for k in config.agents]


def _fmt(x: float, digits: int = 0) -> str:
    return "–" if math.isnan(x) else f"{x:,.{digits}f}"


def _ci(ci: tuple[float, float], digits: int = 0) -> str:
    return f"[{_fmt(ci[0], digits)}, {_fmt(ci[1], digits)}]"


def _p(p: float) -> str:
    if math.isnan(p):
        return "–"
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


def _next(seeds: np.random.SeedSequence) -> np.random.SeedSequence:
    """The next child of the report's seed: each statistic gets its own stream, in table order."""
    return seeds.spawn(1)[0]


def _agent_table(
    by_agent: dict[str, list[RunResult]], scenario: Scenario, seeds: np.random.SeedSequence
) -> list[str]:
    n_doors = len(scenario.doors)
    lines = [
        "| agent | runs | total reward: mean [95% CI] | IQM | reward / 10k steps, last 10%: "
        "mean [95% CI] | runs with a subgoal near a doorway | doorways with a subgoal, per run "
        f"(of {n_doors}) | macros / run | macro success rate |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for agent, rs in by_agent.items():
        total = summarise(np.array([r.total_reward for r in rs]), _next(seeds))
        last = summarise(np.array([r.reward_per_10k(0.9) for r in rs]), _next(seeds))
        doors = np.array([r.doorways_with_subgoal(scenario) for r in rs])
        near = np.mean([any(r.macro_doorways(scenario)) for r in rs])
        macros = np.mean([len(r.macro_names) for r in rs])
        executions = sum(int(r.macro_executions.sum()) for r in rs)
        successes = sum(int(r.macro_successes.sum()) for r in rs)
        rate = f"{successes / executions:.1%}" if executions else "–"
        lines.append(
            f"| {agent} | {total.n} | {_fmt(total.mean)} {_ci(total.ci)} | {_fmt(total.iqm)} | "
            f"{_fmt(last.mean, 1)} {_ci(last.ci, 1)} | {near:.0%} | {doors.mean():.2f} | "
            f"{macros:.1f} | {rate} |"
        )
    return lines


def _pair_table(by_agent: dict[str, list[RunResult]], seeds: np.random.SeedSequence) -> list[str]:
    lines = [
        "| B vs A | mean(B) − mean(A) [95% CI] | paired by seed | Welch t-test p | "
        "Mann-Whitney U p | P(B > A) |",
        "|---|---|---|---|---|---|",
    ]
    for (name_a, a), (name_b, b) in itertools.combinations(by_agent.items(), 2):
        # run k of every agent has seed k: pair them when both agents have the same runs
        paired = sorted(r.run for r in a) == sorted(r.run for r in b)
        xa = np.array([r.total_reward for r in sorted(a, key=lambda r: r.run)])
        xb = np.array([r.total_reward for r in sorted(b, key=lambda r: r.run)])
        c = compare(xa, xb, _next(seeds), paired=paired)
        lines.append(
            f"| {name_b} vs {name_a} | {_fmt(c.difference)} {_ci(c.ci)} | "
            f"{'yes' if c.paired else 'no'} | {_p(c.welch_p)} | {_p(c.mannwhitney_p)} | "
            f"{c.p_improvement:.2f} |"
        )
    return lines


def _phase_lines(
    by_agent: dict[str, list[RunResult]], scenario: Scenario, seeds: np.random.SeedSequence
) -> list[str]:
    """For food that moves: each agent's food per phase and its recovery after a change."""
    runs = next(iter(by_agent.values()), [])
    spans = phase_spans(scenario, runs[0].steps) if runs else []
    if not spans:
        return []
    window = f"food in the first {RECOVERY_STEPS // 1000}k steps after a change"
    lines = [
        "## The food's phases",
        "",
        f"| agent | {' | '.join(s.label for s in spans)} | {window} |",
        "|---|" + "---|" * (len(spans) + 1),
    ]
    try:
        for agent, rs in by_agent.items():
            cells = [summarise(span_food(rs, s), _next(seeds)) for s in spans]
            back = recovery(rs, spans)
            rec = summarise(back, _next(seeds)) if len(back) else None
            shown = [f"{_fmt(c.mean)} {_ci(c.ci)}" for c in cells]
            shown.append(f"{_fmt(rec.mean, 1)} {_ci(rec.ci, 1)}" if rec else "–")
            lines.append(f"| {agent} | {' | '.join(shown)} |")
    except ValueError as err:  # a phase boundary between two points of the curves
        return ["## The food's phases", "", f"Not shown: {err} (choose a --curve-stride that "
                "divides every phase's steps).", ""]  # fmt: skip
    return [*lines, "", "Each phase's food (its rooms and steps, mean [95 % CI]); recovery, "
            f"the last column: a run's food in the first {RECOVERY_STEPS:,} steps of each phase "
            "after the first, averaged over those phases.", ""]  # fmt: skip


def _provenance_line(folder: Folder) -> list[str]:
    prov = read_provenance(folder.path / "provenance.json")
    if prov is None:
        return []
    commit = prov.get("git_commit")
    if isinstance(commit, str) and commit:
        code = f"commit `{commit[:12]}`" + (
            " (with local changes)" if prov.get("git_dirty") else ""
        )
    else:
        code = "not from a git checkout"
    return [
        f"acquire_pymunk {prov.get('package_version')}, "
        + code
        + f"; Python {prov.get('python')}, NumPy {prov.get('numpy')}, Pymunk {prov.get('pymunk')}, "
        f"numba {prov.get('numba')}; {prov.get('platform')}; started {prov.get('started_at')} "
        "(`provenance.json` has the full record).",
        "",
    ]


def _split_lines(agent: str, partition, runs: list[RunResult], seeds) -> list[str]:
    """The paper's split of one discovering agent's runs (Figure 2 right, in numbers)."""
    near = partition.frequent_near_doorway
    lines = [
        f"## The paper's split of the {agent} runs",
        "",
        f"{agent} runs with a macro ending in a tile chosen ≥ {partition.threshold} times: "
        f"{len(partition.frequent)} of {len(runs)}"
        + ("" if math.isnan(near) else f" ({near:.0%} of those macros near a doorway)")
        + ".",
    ]
    for name, group in (("frequent", partition.frequent), ("other", partition.other)):
        if group:
            st = summarise(np.array([r.total_reward for r in group]), _next(seeds))
            last = np.mean([r.reward_per_10k(0.9) for r in group])
            lines.append(
                f"- {name}: total reward {_fmt(st.mean)} {_ci(st.ci)}, "
                f"last-10% reward/10k {last:.1f}"
            )
    return [*lines, ""]


def _header_lines(folder: Folder, by_agent: dict[str, list[RunResult]]) -> list[str]:
    config, out = folder.config, folder.path
    return [
        f"# acQuire-macros experiment: {folder.scenario.name}, {config.backend.value} backend",
        "",
        "Reproduce with (into another folder: change `--out`):",
        "",
        "```sh",
        command_for(out),
        "```",
        "",
        *_provenance_line(folder),
        "The agents (`config.toml` holds each one's whole configuration):",
        "",
        *_agents_list(config),
        "",
        f"{config.runs} runs x {config.steps:,} steps per agent; "
        f"root seed {config.seed}; run k of every agent has the same seed. Finished runs: "
        + ", ".join(f"{a} {len(rs)}/{config.runs}" for a, rs in by_agent.items())
        + ".",
        "",
        *_carried_lines(folder, by_agent),
    ]


def _carried_lines(folder: Folder, by_agent: dict[str, list[RunResult]]) -> list[str]:
    """Where the runs' carried macros came from (``--init-from``), and how many each run has."""
    from acquire_pymunk.experiments.folder import PROVENANCE_FILE
    from acquire_pymunk.experiments.provenance import read_provenance

    if not folder.config.init_from:
        return []
    source = "?"
    record = read_provenance(folder.path / PROVENANCE_FILE) or {}
    for r in [record, *reversed(record.get("history", []))]:
        argv = r.get("command_line") or []
        if "--init-from" in argv[:-1]:
            source = argv[argv.index("--init-from") + 1]
            break
    counts = {a: sorted({sum(n.startswith("carried-") for n in r.macro_names) for r in rs})
              for a, rs in by_agent.items()}  # fmt: skip
    shown = "; ".join(f"{a}: {'–'.join(map(str, (c[0], c[-1])) if len(c) > 1 else map(str, c))}"
                      for a, c in counts.items() if c)  # fmt: skip
    return [
        f"Every run starts from the macros of a trained agent (`--init-from {source}`; the "
        f"folder's own copies are in `init/`). Carried macros per run: {shown}.",
        "",
    ]


def _peer(kind) -> bool:
    """Whether a discovering kind takes its subgoals from elsewhere than acQuire's reward peaks."""
    return kind.discovery is not None and kind.discovery.subgoal_source != "discovered"


def write_report(out_dir: str | Path, *, log_scale: bool = False) -> Path:
    """Write the figures, ``report.md``, ``summary.json``, ``runs.csv`` and ``curves.csv``."""
    from acquire_pymunk.experiments.figures import fig2_left, fig2_right, partition_runs

    folder = open_folder(out_dir)
    out, config, scenario = folder.path, folder.config, folder.scenario
    results = load_results(out)
    write_tables(out, results, scenario)
    order = list(config.names)
    kinds = {k.name: k for k in config.agents}
    by_agent: dict[str, list[RunResult]] = {}
    for r in sorted(results, key=lambda r: (order.index(r.agent), r.run)):
        by_agent.setdefault(r.agent, []).append(r)
    discovering = [a for a in by_agent if kinds[a].role is AgentRole.DISCOVERS]
    partitions = {a: partition_runs(by_agent[a], scenario) for a in discovering}
    first = by_agent[discovering[0]] if discovering else []
    # a peer's map is titled with its name; acQuire's (subgoals from reward peaks) as the paper's
    named = {"agent": f"`{discovering[0]}`"} if discovering and _peer(kinds[discovering[0]]) else {}
    save_figure_atomic(fig2_left(scenario, first, **named), out / FIGURES[0])
    others = {a: f"fig2_left_{a}.png" for a in discovering[1:]}  # each discovering learner's
    for a, name in others.items():
        save_figure_atomic(fig2_left(scenario, by_agent[a], agent=f"`{a}`"), out / name)
    right = fig2_right(
        partitions, by_agent, kinds=kinds, log_scale=log_scale, scenario_name=scenario.name
    )
    save_figure_atomic(right, out / FIGURES[1])
    seeds = np.random.SeedSequence(config.seed, spawn_key=(_STATS_KEY,))
    lines = [
        *_header_lines(folder, by_agent),
        f"## Per agent ({CONFIDENCE:.0%} percentile-bootstrap CIs of the mean, 10,000 resamples)",
        "",
        *_agent_table(by_agent, scenario, seeds),
        "",
        "IQM: interquartile mean. A subgoal is near a doorway when one of its regions is centred "
        "within 2.5 ft of the doorway's centre; macro success rate: the share of macro executions "
        "that ended in their subgoal.",
        "",
    ]
    lines += _phase_lines(by_agent, scenario, seeds)
    if len(by_agent) > 1:
        lines += [
            "## Pairwise comparisons of total reward",
            "",
            *_pair_table(by_agent, seeds),
            "",
            "P(B > A): the probability that a run of B earns more than a run of A (ties count "
            "half), the Mann-Whitney U statistic over n·m.",
            "",
        ]
    for agent, partition in partitions.items():
        lines += _split_lines(agent, partition, by_agent[agent], seeds)
    evaluation = read_evaluation(out)
    if evaluation:
        lines += evaluation_lines(evaluation, _next(seeds))
    lines += [
        "## Figure 2",
        "",
        f"![subgoal locations]({FIGURES[0]})",
        "",
        *(
            line
            for a, name in others.items()
            for line in (f"![{a}: subgoal locations]({name})", "")
        ),
        f"![cumulative reward]({FIGURES[1]})",
        "",
        "Tables for pandas or R: `runs.csv` (one row per run) and `curves.csv` (agent, run, step, "
        "cumulative reward).",
        "",
    ]
    path = out / "report.md"
    write_text_atomic(path, "\n".join(lines))
    return path
