"""The macro-lever ablation: each lever alone and combined, with controls, paired with primitive.

    python benchmarks/macro_levers.py --out results/levers [--runs 10] [--steps 300000]
        [--seed 1] [--scenario two_rooms] [--workers 2] [--only NAME ...]

Every variant is an agent file in ``docs/results/macro-levers/`` (a kind's whole configuration;
the variants change the paper's configuration, one lever at a time, as their descriptions say),
run beside the registered ``primitive`` kind in one experiment folder, so run k of every variant
has the same seed (same world, same food, same first exploration draws). The folder resumes like
any other. ``levers.md`` in the folder gives, per variant: total food with its 95 % bootstrap CI,
the paired difference from primitive (CI, wins), the ratio of means, macro runs and their
success rate; then the paired comparisons of :data:`PAIRS` whose variants ran.

The controls answer "why": ``*-unreachable`` variants are the same agents whose subgoals can never
be reached (a discovered macro's band is empty; the doorway macros' radius is 0.01 ft), so any
gain they keep comes from the levers themselves, not from reaching useful subgoals.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from acquire_pymunk.experiments import (
    ExperimentConfig,
    LocalExecutor,
    agent_kind,
    read_agent_file,
    run_experiment,
)
from acquire_pymunk.experiments.stats import compare, summarise

VARIANTS_DIR = Path(__file__).resolve().parents[1] / "docs" / "results" / "macro-levers"
"""The variants' agent files."""


def variants() -> dict:
    """Every variant by name: ``primitive`` first, then the agent files in name order."""
    files = sorted(VARIANTS_DIR.glob("*.toml"))
    return {"primitive": agent_kind("primitive"), **{f.stem: read_agent_file(f) for f in files}}


def table(results, kinds: dict, seed: int) -> list[str]:
    """The ablation table (markdown lines), every variant paired with primitive."""
    names = list(kinds)
    by = {n: sorted((r for r in results if r.agent == n), key=lambda r: r.run) for n in names}
    seeds = np.random.SeedSequence(seed, spawn_key=(12,))
    prim = np.array([r.total_reward for r in by["primitive"]], dtype=float)
    lines = [
        "| variant | what | total food (95 % CI) | vs primitive: paired diff (95 % CI) | wins "
        "| ratio | macro runs / run | success |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for n in names:
        runs = by[n]
        if not runs:
            continue
        x = np.array([r.total_reward for r in runs], dtype=float)
        st = summarise(x, seeds.spawn(1)[0])
        cell = f"{st.mean:,.0f} [{st.ci[0]:,.0f}, {st.ci[1]:,.0f}]"
        if n == "primitive" or len(x) != len(prim):
            diff = wins = ratio = "–"
        else:
            c = compare(prim, x, seeds.spawn(1)[0], paired=True)
            diff = f"{c.difference:+,.0f} [{c.ci[0]:+,.0f}, {c.ci[1]:+,.0f}]"
            wins = f"{int((x > prim).sum())}/{len(x)}"
            ratio = f"{x.mean() / prim.mean():.2f}" if prim.mean() > 0 else "–"
        ex = sum(int(r.macro_executions.sum()) for r in runs)
        ok = sum(int(r.macro_successes.sum()) for r in runs)
        macro = f"{ex / len(runs):,.0f}" if ex else "0"
        success = f"{ok / ex:.1%}" if ex else "–"
        lines.append(
            f"| {n} | {kinds[n].description} | {cell} | {diff} | {wins} | {ratio} | {macro} | {success} |"
        )
    return lines


PAIRS = [  # (A, B, what B against A shows)
    ("acq-combo-unreachable", "acq-combo", "reaching the subgoals (the control: same levers)"),
    ("acq-combo-cluster", "acq-combo", "approach subgoals instead of the paper's clusters"),
    ("acq-paper", "acq-combo", "the combination against the paper's configuration"),
    ("door-intra-unreachable", "door-intra", "reaching the doorway (the control)"),
    ("door-paper", "door-intra", "intra-option learning for the hand-coded macros"),
    ("door-intra", "acq-combo", "discovered against hand-coded macros"),
    # round 3
    ("acq-combo-room-unreachable", "acq-combo-room", "reaching the subgoals, room initiation"),
    ("acq-combo-perroom-unreachable", "acq-combo-perroom", "reaching the subgoals, one per room"),
    (
        "acq-combo-perroom-room-unreachable",
        "acq-combo-perroom-room",
        "reaching the subgoals, one per room started in it",
    ),
    ("acq-combo", "acq-combo-room", "starting band macros only in their room"),
    ("acq-combo", "acq-combo-perroom", "one macro per room instead of up to 20"),
    ("acq-combo", "acq-combo-perroom-room", "both"),
    (
        "door-intra-interrupt-unreachable",
        "door-intra-interrupt",
        "reaching the doorway, doorway default",
    ),
    ("door-intra-interrupt", "acq-combo-perroom-room", "discovered against hand-coded (defaults)"),
    # round 4
    ("acq-combo-prob-unreachable", "acq-combo-prob", "reaching the subgoals, probability weight"),
    (
        "acq-combo-perroom-room-prob-unreachable",
        "acq-combo-perroom-room-prob",
        "reaching the subgoals, one per room, probability weight",
    ),
    ("acq-combo", "acq-combo-prob", "probability weight instead of greedy"),
    ("acq-combo-perroom-room", "acq-combo-perroom-room-prob", "probability weight, one per room"),
    ("acq-combo-unreachable", "acq-combo-prob-unreachable", "probability weight, in the control"),
    ("door-intra-interrupt", "door-intra-interrupt-prob", "probability weight, doorway macros"),
    (
        "door-intra-interrupt-prob-unreachable",
        "door-intra-interrupt-prob",
        "reaching the doorway, probability weight",
    ),
    # round 5
    ("acq-combo-outside-unreachable", "acq-combo-outside", "reaching the subgoals, outside"),
    (
        "acq-combo-perroom-outside-unreachable",
        "acq-combo-perroom-outside",
        "reaching the subgoals, one per room, outside",
    ),
    ("acq-combo", "acq-combo-outside", "starting band macros only outside their room"),
    ("acq-combo", "acq-combo-perroom-outside", "one per room, started outside it"),
    # round 6
    ("primitive", "primitive-doorless", "the primitive learner without door features"),
    ("primitive-doorless", "acq-doorless", "discovered macros, no door features"),
    ("primitive-doorless", "door-doorless", "hand-coded macros, no door features"),
    ("acq-doorless-unreachable", "acq-doorless", "reaching the subgoals, no door features"),
    ("door-doorless-unreachable", "door-doorless", "reaching the doorway, no door features"),
    ("primitive-doorless", "acq-doorless-unreachable", "the control against primitives"),
    ("door-doorless", "acq-doorless", "discovered against hand-coded, no door features"),
    ("acq-combo-perroom-room", "acq-doorless", "what the door features are worth to acQuire"),
    # round 7
    ("primitive", "door-ctrl", "doorway macros with the door controller"),
    ("door-ctrl-unreachable", "door-ctrl", "reaching the doorway, door controller"),
    ("door-intra-interrupt", "door-ctrl", "the door controller instead of learnt macro policies"),
    ("door-ctrl", "door-ctrl-intra", "no interruption, door controller"),
    ("primitive", "door-paper-ctrl", "SMDP values and fixed policies against primitives"),
    ("door-paper", "door-paper-ctrl", "the door controller, paper's configuration"),
    ("primitive", "acq-ctrl", "discovered subgoals with the door controller"),
    ("acq-ctrl-unreachable", "acq-ctrl", "reaching the subgoals, door controller"),
    ("acq-combo-perroom-room", "acq-ctrl", "the door controller for discovered macros"),
    ("door-ctrl", "acq-ctrl", "discovered against hand-coded, both with the door controller"),
    ("door-ctrl-intra-unreachable", "door-ctrl-intra", "reaching the doorway, no interruption"),
    ("primitive", "door-ctrl-intra", "door controller, no interruption, against primitives"),
    ("primitive", "acq-ctrl-intra", "discovered subgoals, door controller, no interruption"),
    ("acq-ctrl-intra-unreachable", "acq-ctrl-intra", "reaching the subgoals, no interruption"),
    ("acq-ctrl", "acq-ctrl-intra", "no interruption, discovered subgoals, door controller"),
    ("door-ctrl-intra", "acq-ctrl-intra", "discovered against hand-coded, no interruption"),
    ("door-intra", "door-ctrl-intra", "the door controller, no interruption"),
    ("acq-combo-perroom-room", "acq-intra-perroom-room", "no interruption, learnt policies"),
    ("door-intra-interrupt", "door-shaped", "shaped macro rewards, doorway default"),
    ("door-intra", "door-shaped-intra", "shaped macro rewards, doorway, no interruption"),
    ("acq-combo-perroom-room", "acq-shaped", "shaped macro rewards, acQuire default"),
    ("door-intra-interrupt", "door-tilings4", "4 tiling copies, doorway default"),
    ("door-intra", "door-tilings4-intra", "4 tiling copies, doorway, no interruption"),
    ("acq-combo-perroom-room", "acq-tilings4", "4 tiling copies, acQuire default"),
    # round 8
    ("primitive", "door-joint", "doorway default, one joint macro tiling"),
    ("door-joint-unreachable", "door-joint", "reaching the doorway, joint tiling"),
    ("door-intra-interrupt", "door-joint", "the joint tiling, doorway default"),
    ("primitive", "door-joint-intra", "doorway, joint tiling, no interruption"),
    ("door-joint-intra-unreachable", "door-joint-intra", "reaching the doorway, joint, no interr."),
    ("door-intra", "door-joint-intra", "the joint tiling, doorway, no interruption"),
    ("door-joint", "door-joint-intra", "no interruption, joint tiling"),
    ("primitive", "acq-joint", "acQuire default, one joint macro tiling"),
    ("acq-joint-unreachable", "acq-joint", "reaching the subgoals, joint tiling"),
    ("acq-combo-perroom-room", "acq-joint", "the joint tiling, acQuire default"),
    ("primitive", "acq-joint-intra", "acQuire, joint tiling, no interruption"),
    ("acq-joint-intra-unreachable", "acq-joint-intra", "reaching the subgoals, joint, no interr."),
    ("acq-intra-perroom-room", "acq-joint-intra", "the joint tiling, acQuire, no interruption"),
    ("acq-joint", "acq-joint-intra", "no interruption, acQuire, joint tiling"),
    ("door-joint", "acq-joint", "discovered against hand-coded, joint tiling"),
    ("primitive", "door-joint-replay", "doorway, joint, replay, no interruption"),
    ("door-joint-replay-unreachable", "door-joint-replay", "reaching the doorway, replay"),
    ("door-joint-intra", "door-joint-replay", "replay, doorway, joint"),
    ("primitive", "acq-joint-replay", "acQuire, joint, replay, no interruption"),
    ("acq-joint-replay-unreachable", "acq-joint-replay", "reaching the subgoals, replay"),
    ("acq-joint-intra", "acq-joint-replay", "replay, acQuire, joint"),
    ("acq-joint-intra", "acq-joint-intra-r05", "bands half as deep, joint"),
    ("acq-joint-replay", "acq-joint-replay-r05", "bands half as deep, joint + replay"),
    ("door-joint-replay", "acq-joint-replay-r05", "discovered against hand-coded, joint + replay"),
    ("acq-joint-replay", "acq-joint-warm", "warm start of new macros, acQuire, joint + replay"),
    ("acq-joint-intra", "acq-joint-warm", "warm-started replay against none, acQuire, joint"),
    ("acq-joint-warm-unreachable", "acq-joint-warm", "reaching the subgoals, warm start"),
    ("primitive", "acq-joint-warm", "acQuire, joint, warm-started replay"),
    # round 9
    ("acq-joint-intra", "acq-joint-doorsg", "the doorway as subgoal (where the subgoals lie)"),
    ("acq-joint-doorsg", "door-joint-intra", "from step 0, every room (when they exist)"),
    ("primitive", "acq-joint-doorsg", "acQuire, doorway subgoals (a diagnostic)"),
    ("acq-joint-intra", "acq-joint-nearest", "the candidate nearest the door"),
    ("acq-joint-intra", "acq-joint-k5", "discovery from 5 trajectories"),
    ("acq-joint-intra", "acq-joint-nearest-k5", "nearest candidate + 5 trajectories"),
    ("primitive", "acq-joint-nearest", "acQuire, joint, nearest candidate"),
    ("primitive", "acq-joint-k5", "acQuire, joint, 5 trajectories"),
    ("primitive", "acq-joint-nearest-k5", "acQuire, joint, nearest, 5 trajectories"),
    ("acq-joint-nearest-k5-unreachable", "acq-joint-nearest-k5", "reaching the subgoals, round 9"),
    ("acq-joint-k5-unreachable", "acq-joint-k5", "reaching the subgoals, 5 trajectories"),
    ("acq-combo-perroom-room", "acq-joint-k5", "joint, no interr., k5: the default"),
    ("acq-combo-perroom-room", "acq-joint-k5-replay", "joint, replay, k5: the default"),
    ("acq-joint-k5", "acq-joint-k3", "3 trajectories, not 5"),
    ("acq-joint-k5", "acq-joint-k5-s06", "support 3 of 5, not 4"),
    ("acq-joint-k5", "acq-joint-k5-replay", "replay, discovery from 5 trajectories"),
    ("acq-joint-k3-unreachable", "acq-joint-k3", "reaching the subgoals, 3 trajectories"),
    ("primitive", "acq-joint-k3", "acQuire, joint, 3 trajectories"),
    ("primitive", "acq-joint-k5-s06", "acQuire, joint, support 3 of 5"),
    ("primitive", "acq-joint-k5-replay", "acQuire, joint, 5 trajectories, replay"),
    ("acq-joint-k3", "door-joint-intra", "hand-coded against 3-trajectory discovery"),
    ("acq-joint-k5-replay", "acq-joint-nearest-k5-replay", "nearest candidate, k5 + replay"),
    ("acq-joint-k5-replay", "acq-joint-doorsg-k5-replay", "the doorway as subgoal, k5 + replay"),
    ("acq-joint-doorsg-k5-replay", "door-joint-replay", "from step 0, k5 + replay"),
    ("acq-joint-k5-replay-unreachable", "acq-joint-k5-replay", "reaching the subgoals, k5, replay"),
    ("primitive", "acq-joint-nearest-k5-replay", "acQuire, joint, nearest, k5, replay"),
    ("primitive", "acq-joint-doorsg-k5-replay", "acQuire, doorway subgoals, k5, replay"),
    ("acq-combo-perroom-room", "acq-joint-nearest-k5-replay", "nearest, k5, replay: the default"),
    ("acq-joint-nearest-k5-replay", "acq-joint-nearest-k5-replay-r05", "bands half as deep"),
    ("acq-joint-nearest-k5-replay", "acq-joint-nearest-k5-replay-r025", "bands a quarter as deep"),
    ("primitive", "acq-joint-nearest-k5-replay-r05", "acQuire, nearest, k5, replay, r 0.5"),
    ("primitive", "acq-joint-nearest-k5-replay-r025", "acQuire, nearest, k5, replay, r 0.25"),
    ("acq-joint-doorsg-k5-replay", "acq-joint-nearest-k5-replay-r05", "r 0.5 against the doorway"),
    ("acq-joint-doorsg-k5-replay", "acq-joint-nearest-k5-replay-r025", "r 0.25 vs the doorway"),
]


def pair_table(results, seed: int) -> list[str]:
    """Paired comparisons that say why a gain happens (markdown lines)."""
    by: dict[str, np.ndarray] = {}
    for n in {n for pair in PAIRS for n in pair[:2]}:
        runs = sorted((r for r in results if r.agent == n), key=lambda r: r.run)
        by[n] = np.array([r.total_reward for r in runs], dtype=float)
    seeds = np.random.SeedSequence(seed, spawn_key=(13,))
    lines = [
        "| A | B | what it shows | B − A, paired (95 % CI) | B wins |",
        "|---|---|---|---|---|",
    ]
    for a, b, text in PAIRS:
        if len(by[a]) == 0 or len(by[a]) != len(by[b]):
            continue
        c = compare(by[a], by[b], seeds.spawn(1)[0], paired=True)
        lines.append(
            f"| {a} | {b} | {text} | {c.difference:+,.0f} [{c.ci[0]:+,.0f}, {c.ci[1]:+,.0f}] "
            f"| {int((by[b] > by[a]).sum())}/{len(by[a])} |"
        )
    return lines


def main(argv: list[str] | None = None) -> int:
    every = variants()
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--steps", type=int, default=300_000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--scenario", default="two_rooms")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--only", nargs="+", choices=list(every), help="a subset of variants")
    args = ap.parse_args(argv)
    names = list(args.only or every)
    if "primitive" not in names:
        names.insert(0, "primitive")
    kinds = {n: every[n] for n in names}
    config = ExperimentConfig(
        scenario=args.scenario,
        agents=tuple(kinds.values()),
        runs=args.runs,
        steps=args.steps,
        seed=args.seed,
        curve_stride=min(1000, args.steps),
    )
    results = run_experiment(config, args.out, LocalExecutor(args.workers), command_line=sys.argv)
    lines = [
        f"# Macro levers on {args.scenario}: {args.runs} runs x {args.steps:,} steps, "
        f"root seed {args.seed}",
        "",
        "Each variant changes the paper's configuration as its row says; run k of every variant "
        "has the same seed. CIs: 95 % percentile bootstrap (10,000 resamples); the paired "
        "difference is per seed. Success: the share of macro runs that ended in their subgoal.",
        "",
        *table(results, kinds, args.seed),
        "",
        "Why: paired comparisons between variants (same seeds).",
        "",
        *pair_table(results, args.seed),
        "",
    ]
    (args.out / "levers.md").write_text("\n".join(lines), encoding="utf-8")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
