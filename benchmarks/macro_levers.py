"""Issue 12's ablation: each macro lever alone and combined, with controls, paired with primitive.

    python benchmarks/macro_levers.py --out results/levers [--runs 10] [--steps 300000]
        [--seed 1] [--scenario two_rooms] [--workers 2] [--only NAME ...]

Every variant is a registered agent kind (a :class:`~acquire_pymunk.experiments.Variant` of
``acquire``, ``doorway`` or ``primitive``) over the *paper's* configuration, so one lever is
changed at a time; all of them run in one experiment folder, so run k of every variant has the
same seed (same world, same food, same first exploration draws). The folder resumes like any
other. ``levers.md`` in the folder gives, per variant: total food with its 95 % bootstrap CI, the
paired difference from primitive (CI, wins), the ratio of means, macro runs and their success rate.

The controls answer "why": ``*-unreachable`` variants are the same agents whose subgoals can never
be reached (a discovered macro's band is empty; the doorway macros' radius is 0.01 ft), so any
gain they keep comes from the levers themselves, not from reaching useful subgoals.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from acquire_pymunk.discovery import DiscoveryConfig
from acquire_pymunk.experiments import ExperimentConfig, LocalExecutor, run_experiment
from acquire_pymunk.experiments.registry import (
    AGENT_KINDS,
    PAPER_DISCOVERY,
    PAPER_LEARNING,
    AgentSpec,
    Variant,
    register_agent,
)
from acquire_pymunk.experiments.stats import compare, summarise
from acquire_pymunk.learning import LearningConfig

MARGIN = 0.05
INTRA = {"macro_values": "intra_option"}
INTERRUPT = {"interruption": True, "interruption_margin": MARGIN}
APPROACH = {"subgoal": "approach"}
COMBO = {**INTRA, **INTERRUPT}
PROB = {**COMBO, "intra_option_weight": "probability"}
PERROOM_ROOM = {"filter": "room", "subgoal_initiation": "room"}
DOORLESS = {"main_features": "doorless"}
CONTROLLER = {"macro_policy": "door_controller"}
SHAPED = {"macro_shaping": 0.1}
TILINGS4 = {"macro_tilings": 4}
JOINT = {"macro_features": "joint"}
REPLAY = {"macro_replay": 4}
NEAREST = {"candidate_order": "nearest"}
K5 = {"k": 5}

# name: (base, learning changes, discovery changes, what it is)
VARIANTS: dict[str, tuple[str, dict, dict, str]] = {
    "primitive": ("primitive", {}, {}, "primitive actions only"),
    "acq-paper": ("acquire", {}, {}, "acQuire, the paper's configuration"),
    "acq-intra": ("acquire", INTRA, {}, "+ intra-option macro values"),
    "acq-interrupt": ("acquire", INTERRUPT, {}, f"+ interruption (margin {MARGIN})"),
    "acq-explore": ("acquire", {"exploration": "primitives"}, {}, "+ ε over primitives only"),
    "acq-zero": ("acquire", {"new_macro_value": "zero"}, {}, "+ new macros' value 0"),
    "acq-timeout20": ("acquire", {"macro_timeout": 20}, {}, "+ macro timeout 20"),
    "acq-approach": ("acquire", {}, APPROACH, "+ approach subgoals"),
    "acq-region": ("acquire", {}, {"subgoal": "region"}, "+ region subgoals"),
    "acq-combo": ("acquire", {**INTRA, **INTERRUPT}, APPROACH, "intra + interrupt + approach"),
    "acq-combo-no-intra": ("acquire", INTERRUPT, APPROACH, "combo without intra-option"),
    "acq-combo-no-interrupt": ("acquire", INTRA, APPROACH, "combo without interruption"),
    "acq-combo-cluster": ("acquire", {**INTRA, **INTERRUPT}, {}, "combo, cluster subgoals"),
    "acq-combo-explore": (
        "acquire", {**INTRA, **INTERRUPT, "exploration": "primitives"}, APPROACH,
        "combo + ε over primitives",
    ),
    "acq-combo-unreachable": (
        "acquire", {**INTRA, **INTERRUPT}, {"subgoal": "unreachable"},
        "CONTROL: combo, subgoals never reached",
    ),
    # round 2: variations of the combination (chosen after round 1's table)
    "acq-combo-room": (
        "acquire", {**INTRA, **INTERRUPT}, {**APPROACH, "subgoal_initiation": "room"},
        "combo, band macros start only in their room",
    ),
    "acq-combo-r2": (
        "acquire", {**INTRA, **INTERRUPT}, {**APPROACH, "subgoal_radius_scale": 2.0},
        "combo, band radius 2√5",
    ),
    "acq-combo-margin0": (
        "acquire", {**INTRA, "interruption": True}, APPROACH, "combo, interruption margin 0",
    ),
    "acq-combo-margin02": (
        "acquire", {**INTRA, "interruption": True, "interruption_margin": 0.2}, APPROACH,
        "combo, interruption margin 0.2",
    ),
    "acq-combo-zero": (
        "acquire", {**INTRA, **INTERRUPT, "new_macro_value": "zero"}, APPROACH,
        "combo + new macros' value 0",
    ),
    "acq-combo-both": (
        "acquire", {"macro_values": "both", **INTERRUPT}, APPROACH, "combo, intra-option + SMDP",
    ),
    "acq-combo-auto": (
        "acquire", {**INTRA, **INTERRUPT}, {**APPROACH, "filter": "auto"}, "combo + auto filter",
    ),
    # round 3 (this session's defaults were chosen on root seed 1; run on root seed 2): where
    # band macros may start, one macro per room, their own discount, and the controls of each
    "acq-combo-room-unreachable": (
        "acquire", COMBO, {"subgoal": "unreachable", "subgoal_initiation": "room"},
        "CONTROL: combo-room, subgoals never reached",
    ),
    "acq-combo-perroom": (
        "acquire", COMBO, {**APPROACH, "filter": "room"}, "combo, one macro per room",
    ),
    "acq-combo-perroom-unreachable": (
        "acquire", COMBO, {"subgoal": "unreachable", "filter": "room"},
        "CONTROL: combo-perroom, subgoals never reached",
    ),
    "acq-combo-perroom-room": (
        "acquire", COMBO, {**APPROACH, "filter": "room", "subgoal_initiation": "room"},
        "combo, one macro per room, started only in it",
    ),
    "acq-combo-perroom-room-unreachable": (
        "acquire", COMBO,
        {"subgoal": "unreachable", "filter": "room", "subgoal_initiation": "room"},
        "CONTROL: combo-perroom-room, subgoals never reached",
    ),
    "acq-combo-room-both": (
        "acquire", {"macro_values": "both", **INTERRUPT},
        {**APPROACH, "subgoal_initiation": "room"}, "combo-room, intra-option + SMDP",
    ),
    "acq-combo-mgamma95": (
        "acquire", {**COMBO, "macro_gamma": 0.95}, APPROACH, "combo, macros' own discount 0.95",
    ),
    # round 4 (root seed 3, 30 runs): intra-option updates weighted by the macro policy's
    # probability of the action, on the combination and on one macro per room started in it
    "acq-combo-prob": ("acquire", PROB, APPROACH, "combo, intra-option weight = probability"),
    "acq-combo-prob-unreachable": (
        "acquire", PROB, {"subgoal": "unreachable"}, "CONTROL: combo-prob, subgoals never reached",
    ),
    "acq-combo-perroom-room-prob": (
        "acquire", PROB, {**APPROACH, "filter": "room", "subgoal_initiation": "room"},
        "combo-perroom-room, intra-option weight = probability",
    ),
    "acq-combo-perroom-room-prob-unreachable": (
        "acquire", PROB, {"subgoal": "unreachable", "filter": "room", "subgoal_initiation": "room"},
        "CONTROL: combo-perroom-room-prob, subgoals never reached",
    ),
    # round 5 (root seed 4, 30 runs): band macros that start only outside their room, i.e.
    # that take the robot into it (the robot spends ~80 % of its steps with the food elsewhere)
    "acq-combo-outside": (
        "acquire", COMBO, {**APPROACH, "subgoal_initiation": "outside"},
        "combo, band macros start only outside their room",
    ),
    "acq-combo-outside-unreachable": (
        "acquire", COMBO, {"subgoal": "unreachable", "subgoal_initiation": "outside"},
        "CONTROL: combo-outside, subgoals never reached",
    ),
    "acq-combo-perroom-outside": (
        "acquire", COMBO, {**APPROACH, "filter": "room", "subgoal_initiation": "outside"},
        "combo, one macro per room, started outside it",
    ),
    "acq-combo-perroom-outside-unreachable": (
        "acquire", COMBO,
        {"subgoal": "unreachable", "filter": "room", "subgoal_initiation": "outside"},
        "CONTROL: combo-perroom-outside, subgoals never reached",
    ),
    "door-outside": (
        "doorway", {**COMBO, "doorway_initiation": "outside"}, {},
        "doorway + intra + interrupt, each macro started outside its room (enter the room)",
    ),
    "door-outside-unreachable": (
        "doorway", {**COMBO, "doorway_initiation": "outside", "doorway_radius": 0.01}, {},
        "CONTROL: door-outside, doorway radius 0.01 ft",
    ),
    # round 6 (root seed 8): a world in which the main values cannot see the door (the main
    # tiling without door distance and bearing; the macros' own values still see it). The
    # acQuire default since this round is acq-combo-perroom-room.
    "primitive-doorless": ("primitive", DOORLESS, {}, "primitive, main values blind to the door"),
    "acq-doorless": (
        "acquire", {**COMBO, **DOORLESS}, {**APPROACH, **PERROOM_ROOM},
        "combo-perroom-room (the default), main values blind to the door",
    ),
    "acq-doorless-unreachable": (
        "acquire", {**COMBO, **DOORLESS}, {"subgoal": "unreachable", **PERROOM_ROOM},
        "CONTROL: acq-doorless, subgoals never reached",
    ),
    "door-doorless": (
        "doorway", {**COMBO, **DOORLESS}, {},
        "doorway + intra + interrupt, main values blind to the door",
    ),
    "door-doorless-unreachable": (
        "doorway", {**COMBO, **DOORLESS, "doorway_radius": 0.01}, {},
        "CONTROL: door-doorless, doorway radius 0.01 ft",
    ),
    # round 7 (root seed 11): macros whose policy is a fixed door controller (the scripted
    # forager's steering to the doorway) instead of their own learnt values: do macros that
    # work from the first step, as McGovern & Sutton's (1998), beat primitives here?
    "door-ctrl": (
        "doorway", {**COMBO, **CONTROLLER}, {},
        "doorway + intra + interrupt, the door controller as the macros' policy",
    ),
    "door-ctrl-unreachable": (
        "doorway", {**COMBO, **CONTROLLER, "doorway_radius": 0.01}, {},
        "CONTROL: door-ctrl, doorway radius 0.01 ft",
    ),
    "door-ctrl-intra": (
        "doorway", {**INTRA, **CONTROLLER}, {},
        "doorway + intra-option, the door controller, no interruption",
    ),
    "door-paper-ctrl": (
        "doorway", CONTROLLER, {},
        "doorway macros, the paper's configuration, the door controller (nearest to McGovern & Sutton's)",
    ),
    "acq-ctrl": (
        "acquire", {**COMBO, **CONTROLLER}, {**APPROACH, **PERROOM_ROOM},
        "combo-perroom-room (the default), the door controller as the macros' policy",
    ),
    "acq-ctrl-unreachable": (
        "acquire", {**COMBO, **CONTROLLER}, {"subgoal": "unreachable", **PERROOM_ROOM},
        "CONTROL: acq-ctrl, subgoals never reached",
    ),
    # round 7, second part: without interruption (which cuts good macros short)
    "door-ctrl-intra-unreachable": (
        "doorway", {**INTRA, **CONTROLLER, "doorway_radius": 0.01}, {},
        "CONTROL: door-ctrl-intra, doorway radius 0.01 ft",
    ),
    "acq-ctrl-intra": (
        "acquire", {**INTRA, **CONTROLLER}, {**APPROACH, **PERROOM_ROOM},
        "one macro per room, started in it, intra-option, the door controller, no interruption",
    ),
    "acq-ctrl-intra-unreachable": (
        "acquire", {**INTRA, **CONTROLLER}, {"subgoal": "unreachable", **PERROOM_ROOM},
        "CONTROL: acq-ctrl-intra, subgoals never reached",
    ),
    "acq-intra-perroom-room": (
        "acquire", INTRA, {**APPROACH, **PERROOM_ROOM},
        "one macro per room, started in it, intra-option, learnt policies, no interruption",
    ),
    # round 7, third part: learnt policies with a shaped pseudo-reward (macro_shaping)
    "door-shaped": (
        "doorway", {**COMBO, **SHAPED}, {}, "doorway + intra + interrupt, shaped macro rewards",
    ),
    "door-shaped-intra": (
        "doorway", {**INTRA, **SHAPED}, {}, "doorway + intra-option, shaped macro rewards",
    ),
    "acq-shaped": (
        "acquire", {**COMBO, **SHAPED}, {**APPROACH, **PERROOM_ROOM},
        "combo-perroom-room (the default), shaped macro rewards",
    ),
    # ... and with 4 displaced copies of the macros' own tilings (macro_tilings)
    "door-tilings4": (
        "doorway", {**COMBO, **TILINGS4}, {},
        "doorway + intra + interrupt, 4 copies of the macros' tilings",
    ),
    "door-tilings4-intra": (
        "doorway", {**INTRA, **TILINGS4}, {},
        "doorway + intra-option, 4 copies of the macros' tilings",
    ),
    "acq-tilings4": (
        "acquire", {**COMBO, **TILINGS4}, {**APPROACH, **PERROOM_ROOM},
        "combo-perroom-room (the default), 4 copies of the macros' tilings",
    ),
    # round 8 (root seed 13): the macros' own values on one joint tiling (macro_features)
    "door-joint": (
        "doorway", {**COMBO, **JOINT}, {},
        "doorway + intra + interrupt, the macros' values on one joint tiling",
    ),
    "door-joint-unreachable": (
        "doorway", {**COMBO, **JOINT, "doorway_radius": 0.01}, {},
        "CONTROL: door-joint, doorway radius 0.01 ft",
    ),
    "door-joint-intra": (
        "doorway", {**INTRA, **JOINT}, {},
        "doorway + intra-option, one joint macro tiling, no interruption",
    ),
    "door-joint-intra-unreachable": (
        "doorway", {**INTRA, **JOINT, "doorway_radius": 0.01}, {},
        "CONTROL: door-joint-intra, doorway radius 0.01 ft",
    ),
    "acq-joint": (
        "acquire", {**COMBO, **JOINT}, {**APPROACH, **PERROOM_ROOM},
        "combo-perroom-room (the default), the macros' values on one joint tiling",
    ),
    "acq-joint-unreachable": (
        "acquire", {**COMBO, **JOINT}, {"subgoal": "unreachable", **PERROOM_ROOM},
        "CONTROL: acq-joint, subgoals never reached",
    ),
    "acq-joint-intra": (
        "acquire", {**INTRA, **JOINT}, {**APPROACH, **PERROOM_ROOM},
        "one macro per room, started in it, intra-option, one joint macro tiling, no interruption",
    ),
    "acq-joint-intra-unreachable": (
        "acquire", {**INTRA, **JOINT}, {"subgoal": "unreachable", **PERROOM_ROOM},
        "CONTROL: acq-joint-intra, subgoals never reached",
    ),
    # round 8, second part: + experience replay of the macros' own values (macro_replay)
    "door-joint-replay": (
        "doorway", {**INTRA, **JOINT, **REPLAY}, {},
        "door-joint-intra + replay of 4 transitions per step",
    ),
    "door-joint-replay-unreachable": (
        "doorway", {**INTRA, **JOINT, **REPLAY, "doorway_radius": 0.01}, {},
        "CONTROL: door-joint-replay, doorway radius 0.01 ft",
    ),
    "acq-joint-replay": (
        "acquire", {**INTRA, **JOINT, **REPLAY}, {**APPROACH, **PERROOM_ROOM},
        "acq-joint-intra + replay of 4 transitions per step",
    ),
    "acq-joint-replay-unreachable": (
        "acquire", {**INTRA, **JOINT, **REPLAY}, {"subgoal": "unreachable", **PERROOM_ROOM},
        "CONTROL: acq-joint-replay, subgoals never reached",
    ),
    # ... and with subgoal bands half as deep (is the band's size why replay does not help?)
    "acq-joint-intra-r05": (
        "acquire", {**INTRA, **JOINT}, {**APPROACH, **PERROOM_ROOM, "subgoal_radius_scale": 0.5},
        "acq-joint-intra, approach bands r = 0.5 √threshold",
    ),
    "acq-joint-replay-r05": (
        "acquire", {**INTRA, **JOINT, **REPLAY},
        {**APPROACH, **PERROOM_ROOM, "subgoal_radius_scale": 0.5},
        "acq-joint-replay, approach bands r = 0.5 √threshold",
    ),
    # ... and with a warm start: the replay memory fills from step 0, a new macro learns from it
    "acq-joint-warm": (
        "acquire", {**INTRA, **JOINT, **REPLAY, "macro_replay_warm_start": True},
        {**APPROACH, **PERROOM_ROOM}, "acq-joint-replay, warm start of each new macro",
    ),
    "acq-joint-warm-unreachable": (
        "acquire", {**INTRA, **JOINT, **REPLAY, "macro_replay_warm_start": True},
        {"subgoal": "unreachable", **PERROOM_ROOM}, "CONTROL: acq-joint-warm, subgoals never reached",
    ),
    # round 9 (root seed 15): where and when discovered subgoals appear
    "acq-joint-doorsg": (
        "acquire", {**INTRA, **JOINT}, {**PERROOM_ROOM, "subgoal": "doorway"},
        "DIAGNOSTIC: acq-joint-intra, each macro's subgoal the doorway of its cluster's room",
    ),
    "acq-joint-nearest": (
        "acquire", {**INTRA, **JOINT}, {**APPROACH, **PERROOM_ROOM, **NEAREST},
        "acq-joint-intra, a room's macro from the candidate nearest the door",
    ),
    "acq-joint-k5": (
        "acquire", {**INTRA, **JOINT}, {**APPROACH, **PERROOM_ROOM, **K5},
        "acq-joint-intra, common clusters of the last 5 trajectories (not 10)",
    ),
    "acq-joint-k5-unreachable": (
        "acquire", {**INTRA, **JOINT}, {"subgoal": "unreachable", **PERROOM_ROOM, **K5},
        "CONTROL: acq-joint-k5, subgoals never reached",
    ),
    "acq-joint-nearest-k5": (
        "acquire", {**INTRA, **JOINT}, {**APPROACH, **PERROOM_ROOM, **NEAREST, **K5},
        "acq-joint-intra, nearest candidate, last 5 trajectories",
    ),
    "acq-joint-nearest-k5-unreachable": (
        "acquire", {**INTRA, **JOINT}, {"subgoal": "unreachable", **PERROOM_ROOM, **NEAREST, **K5},
        "CONTROL: acq-joint-nearest-k5, subgoals never reached",
    ),
    # ... round 9, second part: discovery sooner still
    "acq-joint-k3": (
        "acquire", {**INTRA, **JOINT}, {**APPROACH, **PERROOM_ROOM, "k": 3},
        "acq-joint-intra, common clusters of the last 3 trajectories",
    ),
    "acq-joint-k3-unreachable": (
        "acquire", {**INTRA, **JOINT}, {"subgoal": "unreachable", **PERROOM_ROOM, "k": 3},
        "CONTROL: acq-joint-k3, subgoals never reached",
    ),
    "acq-joint-k5-s06": (
        "acquire", {**INTRA, **JOINT}, {**APPROACH, **PERROOM_ROOM, **K5, "min_support": 0.6},
        "acq-joint-k5, a cluster in 3 of the 5 trajectories suffices",
    ),
    "acq-joint-k5-replay": (
        "acquire", {**INTRA, **JOINT, **REPLAY}, {**APPROACH, **PERROOM_ROOM, **K5},
        "acq-joint-k5 + replay of 4 transitions per step",
    ),
    # ... round 9, third part (root seed 17): with early discovery, does the location matter?
    "acq-joint-nearest-k5-replay": (
        "acquire", {**INTRA, **JOINT, **REPLAY}, {**APPROACH, **PERROOM_ROOM, **NEAREST, **K5},
        "acq-joint-k5-replay, a room's macro from the candidate nearest the door",
    ),
    "acq-joint-doorsg-k5-replay": (
        "acquire", {**INTRA, **JOINT, **REPLAY}, {**PERROOM_ROOM, **K5, "subgoal": "doorway"},
        "DIAGNOSTIC: acq-joint-k5-replay, each macro's subgoal the doorway of its cluster's room",
    ),
    "acq-joint-k5-replay-unreachable": (
        "acquire", {**INTRA, **JOINT, **REPLAY}, {"subgoal": "unreachable", **PERROOM_ROOM, **K5},
        "CONTROL: acq-joint-k5-replay, subgoals never reached",
    ),
    "acq-joint-nearest-k5-replay-r05": (
        "acquire", {**INTRA, **JOINT, **REPLAY},
        {**APPROACH, **PERROOM_ROOM, **NEAREST, **K5, "subgoal_radius_scale": 0.5},
        "acq-joint-nearest-k5-replay, approach bands r = 0.5 √threshold",
    ),
    "acq-joint-nearest-k5-replay-r025": (
        "acquire", {**INTRA, **JOINT, **REPLAY},
        {**APPROACH, **PERROOM_ROOM, **NEAREST, **K5, "subgoal_radius_scale": 0.25},
        "acq-joint-nearest-k5-replay, approach bands r = 0.25 √threshold",
    ),
    "door-paper": ("doorway", {}, {}, "doorway macros, the paper's configuration"),
    "door-intra": ("doorway", INTRA, {}, "doorway + intra-option"),
    "door-intra-interrupt": ("doorway", {**INTRA, **INTERRUPT}, {}, "doorway + intra + interrupt"),
    "door-intra-unreachable": (
        "doorway", {**INTRA, "doorway_radius": 0.01}, {},
        "CONTROL: doorway + intra, doorway radius 0.01 ft",
    ),
    "door-intra-interrupt-prob": (
        "doorway", PROB, {}, "doorway + intra + interrupt, intra-option weight = probability",
    ),
    "door-intra-interrupt-prob-unreachable": (
        "doorway", {**PROB, "doorway_radius": 0.01}, {},
        "CONTROL: door-intra-interrupt-prob, doorway radius 0.01 ft",
    ),
    "door-intra-interrupt-unreachable": (
        "doorway", {**COMBO, "doorway_radius": 0.01}, {},
        "CONTROL: doorway + intra + interrupt, doorway radius 0.01 ft",
    ),
}  # fmt: skip


def register_variants() -> None:
    """Register every variant as an agent kind (idempotent)."""
    for name, (base, learning, discovery, text) in VARIANTS.items():
        if name == "primitive":
            continue
        spec = AGENT_KINDS[base]
        register_agent(
            AgentSpec(name, text, Variant(base, learning, discovery), spec.role,
                      records_subgoals=spec.records_subgoals),
            replace=True,
        )  # fmt: skip


def table(results, names: list[str], seed: int) -> list[str]:
    """The ablation table (markdown lines), every variant paired with primitive."""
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
            f"| {n} | {VARIANTS[n][3]} | {cell} | {diff} | {wins} | {ratio} | {macro} | {success} |"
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
    ("door-outside-unreachable", "door-outside", "reaching the doorway, entering macros"),
    ("door-intra-interrupt", "door-outside", "entering the room instead of leaving it"),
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
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--steps", type=int, default=300_000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--scenario", default="two_rooms")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--only", nargs="+", choices=list(VARIANTS), help="a subset of variants")
    args = ap.parse_args(argv)
    register_variants()
    names = list(args.only or VARIANTS)
    if "primitive" not in names:
        names.insert(0, "primitive")
    config = ExperimentConfig(
        scenario=args.scenario,
        agents=tuple(names),
        runs=args.runs,
        steps=args.steps,
        seed=args.seed,
        curve_stride=min(1000, args.steps),
        learning=LearningConfig(**PAPER_LEARNING),
        discovery=DiscoveryConfig(**PAPER_DISCOVERY),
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
        *table(results, names, args.seed),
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
