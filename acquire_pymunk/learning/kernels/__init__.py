"""The learning stack's per-step rules, each written once, compiled by numba (``_compiled.kernel``).

These functions *are* the implementation; the Python classes (``TileCoder``, ``ActionValues``,
``MacroBank``, ``AdaptiveKMeans``, the agents) hold their state and call them. By concern:

- :mod:`.records`: the records of arrays the step reads and writes, their slots, switch codes;
- :mod:`.draws`: NumPy's random draws from a shared buffer;
- :mod:`.tiles`: tile coding;
- :mod:`.values`: value sums and TD updates;
- :mod:`.clusters`: adaptive k-means over a grid index;
- :mod:`.support`: the trajectories each cluster appears in (find-common-subsequences);
- :mod:`.macros`: subgoals, termination, the macros' value rules, their records, replay;
- :mod:`.choice`: ε-greedy choice;
- :mod:`.step`: a whole agent step (``agent_step``, ``agent_act``);
- :mod:`.boundary`: the flat entry points Python calls;
- :mod:`.steer`: the scripted forager's controller.

With ``NUMBA_DISABLE_JIT=1`` the same source runs interpreted, for debugging (a test checks it
gives the same run).
"""
