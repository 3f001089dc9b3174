"""Figure 2 (left and right) for chosen agents of an experiment folder, and the doorway split.

    python benchmarks/fig2_variant.py FOLDER AGENT [--with OTHER ...] --out PREFIX

``AGENT`` is a discovering agent (its runs are split as the paper splits them, by subgoal tiles
chosen in at least half of the runs); ``--with`` adds others as plain curves (e.g. primitive).
The folder may be a ``macro_levers.py`` one: its variants are registered first. Writes
``PREFIX_fig2_left.png`` and ``PREFIX_fig2_right.png`` and prints, for ``AGENT``, the runs with a
subgoal within 2.5 ft of a doorway against the others: mean food with 95 % bootstrap CIs, each
group paired with the primitive runs of the same seeds where the folder has them.
"""

from __future__ import annotations

import argparse

import numpy as np

from acquire_pymunk.experiments import load_results
from acquire_pymunk.experiments.figures import fig2_left, fig2_right, partition_runs
from acquire_pymunk.experiments.folder import open_folder
from acquire_pymunk.experiments.stats import compare, summarise


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folder")
    p.add_argument("agent")
    p.add_argument("--with", dest="others", nargs="*", default=["primitive"])
    p.add_argument("--out", required=True, help="path prefix of the two PNG files")
    p.add_argument("--seed", type=int, default=0, help="root seed of the bootstrap")
    args = p.parse_args(argv)
    folder = open_folder(args.folder)
    results = load_results(folder.path)
    by_agent = {
        a: sorted((r for r in results if r.agent == a), key=lambda r: r.run)
        for a in (args.agent, *args.others)
    }
    missing = [a for a, runs in by_agent.items() if not runs]
    if missing:
        raise SystemExit(f"{args.folder}: no runs of {', '.join(missing)}")
    runs = by_agent[args.agent]
    partition = partition_runs(runs, folder.scenario)
    fig2_left(folder.scenario, runs).savefig(f"{args.out}_fig2_left.png", dpi=110)
    kinds = {k.name: k for k in folder.config.agents}
    fig2_right(
        {args.agent: partition}, by_agent, kinds=kinds, scenario_name=folder.scenario.name
    ).savefig(f"{args.out}_fig2_right.png", dpi=110)
    print(f"the paper's split: {len(partition.frequent)} runs with a frequent subgoal tile "
          f"(chosen >= {partition.threshold}x), {len(partition.other)} others")  # fmt: skip
    seeds = np.random.SeedSequence(args.seed)
    x = np.array([r.total_reward for r in runs], dtype=float)
    near = np.array([any(r.macro_doorways(folder.scenario)) for r in runs])
    prim = by_agent.get("primitive")
    paired = prim is not None and [r.run for r in prim] == [r.run for r in runs]
    for name, mask in (("with a subgoal near a doorway", near), ("without", ~near)):
        line = f"{name}: {int(mask.sum())} runs"
        if mask.sum() >= 2:
            st = summarise(x[mask], seeds.spawn(1)[0])
            line += f", {st.mean:,.0f} [{st.ci[0]:,.0f}, {st.ci[1]:,.0f}]"
            if paired:
                p_x = np.array([r.total_reward for r in prim], dtype=float)[mask]
                c = compare(p_x, x[mask], seeds.spawn(1)[0], paired=True)
                line += f"; − primitive {c.difference:+,.0f} [{c.ci[0]:+,.0f}, {c.ci[1]:+,.0f}]"
        print(line)
    if near.sum() >= 2 and (~near).sum() >= 2:
        c = compare(x[~near], x[near], seeds.spawn(1)[0], paired=False)
        print(f"with − without (unpaired): {c.difference:+,.0f} [{c.ci[0]:+,.0f}, {c.ci[1]:+,.0f}]")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
