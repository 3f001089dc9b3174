"""Digests of a short run of every published agent file (``docs/results``): what each file means.

A file is complete (it holds every key), so its meaning changes only with the code; the digests
pin it. ``python -m tests.experiments.agent_file_digests`` prints them for the current code (to
update ``agent_files.json`` after an intended change of behaviour; say so in the commit).
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
DIGESTS = Path(__file__).with_name("agent_files.json")
STEPS, SEED = 3_000, 7


def agent_files() -> list[Path]:
    """Every agent file under ``docs/results`` (study and scenario files aside)."""
    from acquire_pymunk._toml import parse_toml

    out = []
    for p in sorted((ROOT / "docs" / "results").rglob("*.toml")):
        data = parse_toml(p.read_bytes())
        if "agent" in data or "extends" in data:
            out.append(p)
    return out


def world():
    """A two-room world with every sensor, so that every file's features are there."""
    import acquire_pymunk as ap
    from acquire_pymunk.scenario import SensorSpec

    sensors = SensorSpec(door_sides=True, compass=True, came_from=True)
    return ap.n_room_scenario(2, "row", sensors=sensors)


def digest(path: Path) -> str:
    """The file's whole configuration, and a short run of its agent: its rewards and touched
    weights (a short run of an acQuire agent makes no macro yet: the configuration tells the
    files apart, the run that they still run as they did)."""
    import acquire_pymunk as ap
    from acquire_pymunk.experiments import read_agent_file
    from acquire_pymunk.experiments.agent_file import kind_to_mapping

    env = ap.ForagingEnv(world(), backend="analytic")
    kind = read_agent_file(path)
    agent = kind.build(env)
    rec = ap.run_agent(env, agent, STEPS, SEED)
    h = hashlib.sha256(json.dumps(kind_to_mapping(kind), sort_keys=True, default=str).encode())
    h.update(rec.rewards.astype(np.uint8).tobytes())
    h.update(rec.running_macro.tobytes())
    if hasattr(agent, "q"):
        touched = np.flatnonzero(agent.q.touched)
        h.update(touched.tobytes())
        h.update(np.ascontiguousarray(agent.q._w[touched, : agent.q.n_actions]).tobytes())
        h.update(np.ascontiguousarray(agent.bank._w[: agent.n_macros]).tobytes())
    return h.hexdigest()[:16]


def all_digests() -> dict[str, str]:
    return {str(p.relative_to(ROOT)): digest(p) for p in agent_files()}


if __name__ == "__main__":
    json.dump(all_digests(), sys.stdout, indent=1)
    print()
