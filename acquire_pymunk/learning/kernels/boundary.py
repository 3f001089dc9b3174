"""The entry points Python calls: ``step_flat`` and ``act_flat`` take the records' arrays one by one.

numba's dispatcher types array arguments in C but tuple arguments in Python, which cost the
primitive agent 30 % of its speed with the records passed whole. So Python passes every array of
the records in :data:`~.records.STEP_RECORDS` order (:func:`flat_records`), and these two rebuild
the records in compiled code, for free. Their parameter lists are generated from the records'
fields, so they cannot drift from them.
"""

from __future__ import annotations

from acquire_pymunk._compiled import kernel
from acquire_pymunk.learning.kernels import records, step

__all__ = ["act_flat", "flat_parameters", "flat_records", "step_flat"]


def flat_parameters() -> list[str]:
    """The flat entry points' parameters after their leading ones: ``{record}_{field}``."""
    return [f"{name}_{f}" for name, rec in records.STEP_RECORDS for f in rec._fields]


def _generate(name: str, lead: str, target: str) -> object:
    params = flat_parameters()
    rebuilt = ", ".join(
        f"{rec.__name__}({', '.join(f'{n}_{f}' for f in rec._fields)})"
        for n, rec in records.STEP_RECORDS
    )
    source = (
        f"def {name}({lead}, {', '.join(params)}):\n"
        f'    """``{target}`` with the records\' arrays one by one."""\n'
        f"    return {target}({lead}, {rebuilt})\n"
    )
    namespace = {"__name__": __name__, target: getattr(step, target)}
    namespace.update({rec.__name__: rec for _, rec in records.STEP_RECORDS})
    exec(compile(source, __file__, "exec"), namespace)  # a real file: numba can cache it
    return kernel(namespace[name])


step_flat = _generate("step_flat", "obs, reward, mode", "agent_step")
act_flat = _generate("act_flat", "obs, mode", "agent_act")


def flat_records(*parts: tuple) -> tuple:
    """The arrays of ``parts`` (the records, in :data:`~.records.STEP_RECORDS` order): the flat
    entry points' arguments after the leading ones."""
    return tuple(a for p in parts for a in p)
