"""Golden digests of short runs, one per agent kind: what "the same behaviour" means in a test.

Each case is a registered kind, or an agent file of a kind that a results page measured
(``docs/results/agents``), run for a fixed number of steps on two_rooms (Pymunk, seed 7).
``python -m tests.learning.golden`` prints the digests of the current code (to update
``golden.json`` after an intended change of behaviour; say so in the commit).
"""

from __future__ import annotations

import hashlib
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

GOLDEN = Path(__file__).with_name("golden.json")
AGENT_FILES = Path(__file__).resolve().parents[2] / "docs" / "results" / "agents"
SEED = 7

CASES = {  # name: (steps, a registered kind or an agent file's stem in AGENT_FILES)
    "primitive": (20_000, "primitive"),
    "primitive-lambda": (20_000, "primitive-lambda"),
    "doorway-paper": (20_000, "doorway-paper"),
    "acquire-paper": (80_000, "acquire-paper"),
    "acquire-paper-auto": (80_000, "acquire-paper"),
    "doorway": (20_000, "doorway"),
    "acquire": (80_000, "acquire"),
    "doorway-interrupt": (20_000, "doorway-interrupt.toml"),
    "acquire-interrupt": (80_000, "acquire-interrupt.toml"),
    "doorway-joint-replay": (20_000, "doorway-joint-replay.toml"),
    "acquire-joint": (80_000, "acquire-joint.toml"),
    "acquire-early-near": (80_000, "acquire-early-near.toml"),
    "acquire-random": (80_000, "acquire-random"),
    "acquire-unreachable": (80_000, "acquire-unreachable"),
    "scripted": (20_000, "scripted"),
    "eigenoptions": (15_000, "eigenoptions"),
    "betweenness": (15_000, "betweenness"),
    "eigenoptions-random": (15_000, "eigenoptions-random"),
    "betweenness-random": (15_000, "betweenness-random"),
    "louvain": (15_000, "louvain"),
    "louvain-random": (15_000, "louvain-random"),
}
"""The digests of ``doorway-joint-replay`` and ``acquire-early-near`` equal the defaults'
(``doorway``, ``acquire``): they are the same configurations, measured before they became
the defaults."""


def kind_of(case: str):
    """The agent kind a case runs."""
    from acquire_pymunk.discovery import AutoFilter, AutoFilterConfig, register_filter
    from acquire_pymunk.experiments import agent_kind, read_agent_file
    from acquire_pymunk.learning import PAPER_LEARNING, LearningConfig

    name = CASES[case][1]
    kind = read_agent_file(AGENT_FILES / name) if name.endswith(".toml") else agent_kind(name)
    if case == "primitive":  # pinned with the paper's macro settings, which it never reads:
        # they change only the shape of its empty macro table (a test checks the rest)
        kind = replace(kind, learning=LearningConfig(**PAPER_LEARNING))
    if case == "acquire-paper-auto":  # the auto filter, made to prune within a short run
        quick = AutoFilterConfig(prune_every=500, prune_age=5000, min_excess_support=0.0,
                                 prune_min_greedy=0.05)  # fmt: skip
        register_filter(AutoFilter(quick, name="auto-quick"), replace=True)
        kind = replace(kind, discovery=replace(kind.discovery, filter="auto-quick"))
    return kind


def _digest(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def digests(case: str, steps: int | None = None, kind=None) -> dict[str, object]:
    """Run ``case`` (:data:`CASES`; or ``kind`` for its steps) on two_rooms (Pymunk) and digest
    what it did."""
    import acquire_pymunk as ap

    env = ap.ForagingEnv("two_rooms", backend="pymunk")
    agent = (kind or kind_of(case)).build(env)
    rec = ap.run_agent(env, agent, steps or CASES[case][0], SEED)
    food = rec.rewards.astype(np.uint8)  # food per step, whatever dtype the record keeps
    assert np.array_equal(food, rec.rewards)
    if not hasattr(agent, "q"):  # the scripted forager learns nothing: what it did
        return {"total_reward": float(rec.total_reward), "rewards": _digest(food),
                "running_macro": _digest(rec.running_macro)}  # fmt: skip
    touched = np.flatnonzero(agent.q.touched)
    main = agent.q._w[touched, : agent.q.n_actions]
    bank = agent.bank._w[: agent.n_macros]
    return {
        "total_reward": float(rec.total_reward),
        "rewards": _digest(food),
        "running_macro": _digest(rec.running_macro),
        "main_weights": _digest(touched, main),
        "macro_weights": _digest(bank),
        "macros": [m.name for m in agent.macros],
        "executions": [m.executions for m in agent.macros],
        "successes": [m.successes for m in agent.macros],
        "dropped": [m.name for m in getattr(agent, "dropped", [])],
    }


if __name__ == "__main__":
    json.dump({c: digests(c) for c in CASES}, sys.stdout, indent=1)
    print()
