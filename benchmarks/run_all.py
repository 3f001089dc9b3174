"""Every speed and memory target of the package in one table: figure, target, pass or short.

    python benchmarks/run_all.py [--quick] [--paper] [--levers paper|default]

One core, Pymunk backend, two_rooms, unless a row says otherwise. Each measurement runs in a fresh
process (so its peak memory is its own), one after the other, so the figures compare like with like.
Compiled kernels are warmed up (compiled or loaded from numba's cache) before any timing starts.

Rows:

- ``env``: ``ForagingEnv.step`` with random actions (forward accelerations three times as likely, so
  the robot roams and collides), full observation; best of three passes; ``gym.make``: the same
  through Gymnasium's wrappers (target: 1.5 × the 59k steps/s it ran at before the world's step
  was compiled).
- ``analytic / pymunk``: the same for the analytic backend, as a ratio.
- ``primitive``: the primitive Q-learner with its env through :func:`run_agent`; ``Q(λ)``: the
  same with eligibility traces (λ = 0.9: a ring of 60 steps' traces updated every step).
- ``acquire``: a fresh acQuire-macros agent (default configuration) learning for 300k steps,
  discovery included.
- ``acquire, 20 macros``: acQuire-macros with 20 macros alive: the agent learns for a while, then
  gets macros for its 20 most visited clusters (``max_macros`` stops it making more), then is timed.
- ``cost growth``: steps/s of a 1M-step acQuire run's state at 900k steps over that at 100k (the
  clusters and macros it grows must not slow it down). Both states are snapshotted during the run
  and timed alternately, so the machine's drift cancels; the note also gives the live rates of the
  run's 2nd and last 10% (the issue's literal definition), which include that drift.
- ``peak memory``: the largest resident set of the 20-macro and the 1M-step processes.
- ``paper / improved preset``: 30 runs × 1M steps of each of the preset's agents on 2 workers:
  estimated from one run of each agent (15 × the sum of their times), or measured with ``--paper``.

"""

from __future__ import annotations

import argparse
import os
import pickle
import resource
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace

import numpy as np

SCENARIO = "two_rooms"


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def env_rate(backend: str, steps: int, made: bool = False) -> float:
    """Steps/s of ForagingEnv.step with roaming random actions (best of three passes); through
    ``gym.make`` (its wrappers) with ``made``."""
    import gymnasium as gym

    import acquire_pymunk as ap
    from acquire_pymunk.validate import validation_action_probabilities

    if made:
        env = gym.make(ap.ENV_ID, scenario=SCENARIO, backend=backend)
    else:
        env = ap.ForagingEnv(SCENARIO, backend=backend)
    dyn = env.unwrapped.scenario.dynamics
    probs = validation_action_probabilities(dyn.n_actions, len(dyn.linear_accelerations))
    actions = np.random.default_rng(0).choice(dyn.n_actions, size=steps, p=probs).tolist()
    best = 0.0
    for _ in range(4):  # the first pass warms up (compiled kernels, caches)
        env.reset(seed=0)
        step = env.step
        t0 = time.perf_counter()
        for a in actions:
            step(a)
        best = max(best, steps / (time.perf_counter() - t0))
    return best


def _configs():
    """The learning and discovery configs of the acquire rows: the paper's (the README's table)
    or, with ``--levers default``, the package defaults (read from the environment, so that the
    isolated processes see it)."""
    from acquire_pymunk.discovery import PAPER_DISCOVERY, DiscoveryConfig
    from acquire_pymunk.learning import PAPER_LEARNING, LearningConfig

    if os.environ.get("ACQUIRE_BENCH_LEVERS", "paper") == "paper":
        return LearningConfig(**PAPER_LEARNING), DiscoveryConfig(**PAPER_DISCOVERY)
    return LearningConfig(), DiscoveryConfig()


def primitive_rate(steps: int, trace_decay: float = 0.0) -> tuple[float, float]:
    """Steps/s and peak MB of the primitive learner with its env (Q(λ) with ``trace_decay``)."""
    import acquire_pymunk as ap
    from acquire_pymunk.learning import LearningConfig

    env = ap.ForagingEnv(SCENARIO, backend="pymunk")
    config = LearningConfig(trace_decay=trace_decay)
    agent = ap.PrimitiveQAgent(env.scenario, env.observation_names, 13, config)
    ap.run_agent(env, agent, 2_000, seed=1)  # warm-up
    t0 = time.perf_counter()
    ap.run_agent(env, agent, steps, seed=0)
    return steps / (time.perf_counter() - t0), _peak_mb()


def acquire_rate(steps: int) -> tuple[float, int, int]:
    """Steps/s of a fresh acQuire-macros agent learning (discovery included), its macros and
    clusters at the end."""
    import acquire_pymunk as ap
    from acquire_pymunk.discovery import AcquireMacrosAgent

    env = ap.ForagingEnv(SCENARIO, backend="pymunk")
    agent = AcquireMacrosAgent(env.scenario, env.observation_names, 13, *_configs())
    ap.run_agent(env, agent, 2_000, seed=1)  # warm-up
    agent = AcquireMacrosAgent(env.scenario, env.observation_names, 13, *_configs())
    t0 = time.perf_counter()
    ap.run_agent(env, agent, steps, seed=0)
    return steps / (time.perf_counter() - t0), agent.n_macros, agent.kmeans.n


def run_seconds(kind: str, steps: int) -> float:
    """Seconds of one run of an agent kind as an experiment runs it (``execute_run``)."""
    from acquire_pymunk.experiments.config import ExperimentConfig
    from acquire_pymunk.experiments.runner import Task, execute_run
    from acquire_pymunk.scenario import load_scenario

    config = ExperimentConfig(agents=(kind,), runs=1, steps=steps, curve_stride=1000)
    return execute_run(Task(config, load_scenario(SCENARIO), config.agents[0], 0)).seconds


def acquire_20_rate(steps: int, warmup: int) -> tuple[float, float, int]:
    """Steps/s and peak MB of acQuire-macros with 20 macros alive, and its cluster count."""
    import acquire_pymunk as ap
    from acquire_pymunk.discovery import AcquireMacrosAgent
    from acquire_pymunk.discovery.subgoals import propose_new_subgoal_macro

    env = ap.ForagingEnv(SCENARIO, backend="pymunk")
    learning, discovery = _configs()
    agent = AcquireMacrosAgent(
        env.scenario, env.observation_names, 13, learning, replace(discovery, max_macros=20)
    )
    ap.run_agent(env, agent, warmup, seed=1)
    km = agent.kmeans
    taken = set(agent.subgoal_clusters.tolist())
    for c in np.argsort(-km.counts, kind="stable"):
        if agent.n_macros == 20:
            break
        if int(c) not in taken:
            agent.create_new_macro(
                propose_new_subgoal_macro(int(c), km.centres, km.counts, [], agent.t)
            )
    assert agent.n_macros == 20
    t0 = time.perf_counter()
    ap.run_agent(env, agent, steps, seed=0)
    rate = steps / (time.perf_counter() - t0)
    assert agent.n_macros == 20
    return rate, _peak_mb(), km.n


def _continue(env, agent, steps: int) -> float:
    """Steps/s of ``steps`` more steps of a run in progress (run_agent's compiled loop; the
    Python loop in versions without it, so that this script times older code too)."""
    from acquire_pymunk.learning.kernels import records as R

    action = int(agent._state.ints[R.I_ACTION])
    try:
        from acquire_pymunk.learning.run import _Run
    except ImportError:  # before the compiled loop
        advance, step = env.advance, agent.step
        t0 = time.perf_counter()
        for _ in range(steps):
            obs, reward = advance(action)
            action = step(reward, obs)
        return steps / (time.perf_counter() - t0)
    run = _Run(env, agent, np.zeros(steps, np.uint8), np.zeros(steps, np.int16), None, [])
    t0 = time.perf_counter()
    run.compiled(run.compiled_loop(), 0, steps, action)
    return steps / (time.perf_counter() - t0)


def long_run(steps: int, snapshots: bool) -> dict:
    """A long acQuire run: its time, peak memory and the live rates of its 2nd and last 10%.

    With ``snapshots``, also the cost of its early and its late state under the same conditions:
    a machine's speed drifts over a minute (this one is a VM), and the live rates of two windows
    of one run compare the agent's growth *and* that drift. So the run is pickled at 10% and at
    90%, and both snapshots are timed alternately, three times each. (The pickles cost memory:
    the peak is only meaningful without them.)
    """
    import acquire_pymunk as ap
    from acquire_pymunk.discovery import AcquireMacrosAgent

    env = ap.ForagingEnv(SCENARIO, backend="pymunk")
    agent = AcquireMacrosAgent(env.scenario, env.observation_names, 13, *_configs())
    window = steps // 10
    marks: dict[int, float] = {}
    saved: dict[int, bytes] = {}

    def progress(t: int) -> None:
        marks[t] = time.perf_counter()
        if snapshots and t in (window, steps - window):
            saved[t] = pickle.dumps((env, agent))
            marks[t] = time.perf_counter()  # the pickling is not part of the run's speed

    t0 = time.perf_counter()
    ap.run_agent(env, agent, steps, seed=0, progress=progress, progress_every=window)
    out = {
        "seconds": time.perf_counter() - t0,
        "live_early": window / (marks[2 * window] - marks[window]),
        "live_late": window / (marks[steps] - marks[steps - window]),
        "clusters": agent.kmeans.n,
        "macros": agent.n_macros,
        "peak_mb": _peak_mb(),
    }
    if snapshots:
        rates: dict[int, list[float]] = {window: [], steps - window: []}
        for _ in range(3):
            for at in rates:
                e, a = pickle.loads(saved[at])
                a._flat = None
                rates[at].append(_continue(e, a, min(window, 30_000)))
        out["early"], out["late"] = (float(np.median(rates[at])) for at in rates)
    return out


def preset_minutes(name: str, keep: str | None = None) -> float:
    """Wall minutes of ``acquire-pymunk run --preset NAME --workers 2`` (the real thing)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = keep or tmp
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "acquire_pymunk.cli", "run", "--preset", name,
             "--workers", "2", "--out", out, "--no-plot"],
            check=True,
        )  # fmt: skip
        return (time.perf_counter() - t0) / 60


def preset_estimate(name: str, steps: int) -> tuple[float, str]:
    """Minutes a preset's 30 runs per agent take on 2 workers, estimated from one run of each
    agent (``steps`` long, scaled to the preset's), and the per-agent seconds."""
    from acquire_pymunk.experiments.config import PRESETS

    p = PRESETS[name]
    scale = p["steps"] / steps
    seconds = {k: isolated(run_seconds, k, steps) * scale for k in p["agents"]}
    minutes = sum(seconds.values()) * p["runs"] / 2 / 60
    return minutes, ", ".join(f"{k} {v:.1f}" for k, v in seconds.items())


def isolated(fn, *args):
    """Run ``fn(*args)`` in a fresh process and return its result."""
    with ProcessPoolExecutor(1) as pool:
        return pool.submit(fn, *args).result()


@dataclass
class Row:
    name: str
    value: float
    unit: str
    target: float
    at_most: bool = False
    note: str = ""

    @property
    def ok(self) -> bool:
        return self.value <= self.target if self.at_most else self.value >= self.target

    def format(self) -> str:
        rel = "≤" if self.at_most else "≥"
        fmt = ",.0f" if abs(self.value) >= 100 else ".2f"
        tfmt = ",.0f" if abs(self.target) >= 100 else ".2f"
        return (
            f"| {self.name} | {self.value:{fmt}} {self.unit} | {rel} {self.target:{tfmt}} "
            f"| {'pass' if self.ok else 'short'} | {self.note} |"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs (200k-step long run)")
    parser.add_argument(
        "--paper", action="store_true",
        help="run the paper and improved presets for real (about 10 minutes), not estimates",
    )  # fmt: skip
    parser.add_argument(
        "--levers", choices=["paper", "default"], default="paper",
        help="the acquire rows' configuration: the paper's (as in the README) or the defaults",
    )  # fmt: skip
    args = parser.parse_args()
    os.environ["ACQUIRE_BENCH_LEVERS"] = args.levers
    env_steps = 50_000 if args.quick else 100_000
    agent_steps = 100_000 if args.quick else 300_000
    long_steps = 200_000 if args.quick else 1_000_000
    live_steps = 300_000
    kernels = os.environ.get("ACQUIRE_PYMUNK_KERNELS", "numba")
    print(f"# {time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores, kernels: {kernels}, "
          f"acquire levers: {args.levers}", flush=True)  # fmt: skip

    rows: list[Row] = []
    pym = isolated(env_rate, "pymunk", env_steps)
    rows.append(Row("env (Pymunk), random actions", pym, "steps/s", 40_000))
    made = isolated(env_rate, "pymunk", env_steps, True)
    rows.append(Row("env through gym.make", made, "steps/s", 88_000,
                    note="1.5 × 59k before the compiled step"))  # fmt: skip
    ana = isolated(env_rate, "analytic", env_steps)
    rows.append(Row("analytic / Pymunk env", ana / pym, "×", 1.0, note=f"analytic {ana:,.0f}/s"))
    prim, prim_mb = isolated(primitive_rate, agent_steps)
    rows.append(
        Row("primitive agent + env", prim, "steps/s", 200_000, note=f"peak {prim_mb:.0f} MB")
    )
    lam, _ = isolated(primitive_rate, agent_steps, 0.9)
    rows.append(Row("Q(λ) agent (λ = 0.9) + env", lam, "steps/s", 200_000,
                    note=f"{lam / prim:.2f} × the one-step learner"))  # fmt: skip
    live, macros, clusters = isolated(acquire_rate, live_steps)
    rows.append(Row(f"acquire agent + env, learning {live_steps // 1000}k steps", live,
                    "steps/s", 100_000, note=f"{macros} macros, {clusters:,} clusters"))  # fmt: skip
    acq, acq_mb, clusters = isolated(acquire_20_rate, agent_steps, 100_000)
    rows.append(Row("acquire agent + env, 20 macros", acq, "steps/s", 80_000,
                    note=f"{clusters:,} clusters"))  # fmt: skip
    long = isolated(long_run, long_steps, True)
    plain = isolated(long_run, long_steps, False)
    k = long_steps // 1000
    rows.append(Row(
        f"cost growth: state at 90% / at 10% of a {k}k-step acquire run",
        long["late"] / long["early"], "×", 0.9,
        note=f"{long['early']:,.0f} → {long['late']:,.0f} steps/s; {long['clusters']:,} "
        f"clusters, {long['macros']} macros; live windows 2nd/last 10%: "
        f"{plain['live_early']:,.0f} → {plain['live_late']:,.0f}",
    ))  # fmt: skip
    rows.append(Row("peak memory, 20 macros", acq_mb, "MB", 400, at_most=True,
                    note=f"{k}k-step run: {plain['peak_mb']:.0f} MB"))  # fmt: skip
    for name, target in (("paper", 10), ("improved", 15)):
        if args.paper:
            minutes = isolated(preset_minutes, name, None)
            note = "measured"
        else:
            minutes, per = preset_estimate(name, long_steps)
            note = f"estimated from one run of each agent (s per 1M steps: {per})"
        rows.append(Row(f"{name} preset, all agents, 2 workers", minutes, "min", target,
                        at_most=True, note=note))  # fmt: skip

    print("| figure | measured | target | | |")
    print("|---|---|---|---|---|")
    for row in rows:
        print(row.format())


if __name__ == "__main__":
    main()
