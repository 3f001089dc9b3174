"""Golden digests of short runs, one per agent kind: what "the same behaviour" means in a test.

``python -m tests.learning.golden`` prints the digests of the current code (to update
``golden.json`` after an intended change of behaviour; say so in the commit).
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

GOLDEN = Path(__file__).with_name("golden.json")
SEED = 7

CASES = {  # name: (steps, DiscoveryConfig overrides); "-improved": the default configuration,
    # the others the paper's (PAPER_LEARNING, PAPER_DISCOVERY)
    "primitive": (20_000, {}),
    "doorway": (20_000, {}),
    "acquire-paper": (80_000, {"filter": "paper"}),
    "acquire-auto": (80_000, {"filter": "auto", "prune_every": 500, "prune_age": 5000,
                              "min_excess_support": 0.0, "prune_min_greedy": 0.05}),
    "doorway-interrupt-improved": (20_000, {}),
    "acquire-interrupt-improved": (80_000, {}),
    "doorway-improved": (20_000, {}),
    "acquire-improved": (80_000, {}),
    "doorway-joint-replay-improved": (20_000, {}),
    "acquire-joint-improved": (80_000, {}),
    "acquire-early-near-improved": (80_000, {}),
}  # fmt: skip
KINDS = {"doorway-interrupt-improved": "doorway-interrupt",
         "acquire-interrupt-improved": "acquire-interrupt",
         "doorway-joint-replay-improved": "doorway-joint-replay",
         "acquire-joint-improved": "acquire-joint",
         "acquire-early-near-improved": "acquire-early-near"}  # fmt: skip
"""Cases that are a registered agent kind's learning and discovery changes over the defaults
(rounds 6-9). Since round 10 the defaults are ``acquire-early-near``'s and ``doorway-joint-replay``'s,
so ``acquire-improved`` and ``doorway-improved`` have their digests, and the defaults before round
10 are ``acquire-interrupt`` and ``doorway-interrupt``, with the digests those cases had then."""


def _digest(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def digests(case: str) -> dict[str, object]:
    """Run ``case`` (:data:`CASES`) on two_rooms (Pymunk) and digest what it did."""
    import acquire_pymunk as ap
    from acquire_pymunk.experiments.registry import AGENT_KINDS, PAPER_DISCOVERY, PAPER_LEARNING

    env = ap.ForagingEnv("two_rooms", backend="pymunk")
    names, n = env.observation_names, int(env.action_space.n)
    paper = not case.endswith("-improved")
    build = AGENT_KINDS[KINDS[case]].build if case in KINDS else None
    learning = ap.LearningConfig(
        **(PAPER_LEARNING if paper else {}), **(build.learning if build else {})
    )
    discovery = ap.DiscoveryConfig(**{**(PAPER_DISCOVERY if paper else {}),
                                      **(build.discovery if build else {}), **CASES[case][1]})  # fmt: skip
    if case == "primitive":
        agent = ap.PrimitiveQAgent(env.scenario, names, n, learning)
    elif case.startswith("doorway"):
        agent = ap.DoorwayMacroAgent(env.scenario, names, n, learning)
    else:
        agent = ap.AcquireMacrosAgent(env.scenario, names, n, learning, discovery)
    rec = ap.run_agent(env, agent, CASES[case][0], SEED)
    touched = np.flatnonzero(agent.q.touched)
    main = agent.q._w[touched, : agent.q.n_actions]
    bank = agent.bank._w[: agent.n_macros]
    return {
        "total_reward": float(rec.total_reward),
        "rewards": _digest(rec.rewards),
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
