"""The entry points Python calls: ``step_flat`` and ``act_flat`` take the records' arrays one by one.

numba's dispatcher types array arguments in C but tuple arguments in Python, which cost the
primitive agent 30 % of its speed with the records passed whole. So Python passes every array of
the records in :data:`~.records.STEP_RECORDS` order (:func:`flat_records`), and these two rebuild
the records in compiled code, for free (``_compiled.flat_entry``, which generates their parameter
lists from the records' fields, so that they cannot drift from them).
"""

from __future__ import annotations

from acquire_pymunk._compiled import flat_entry
from acquire_pymunk.learning.kernels import records, step

__all__ = ["act_flat", "flat_records", "step_flat"]


_RECORDS = tuple(rec for _, rec in records.STEP_RECORDS)

step_flat = flat_entry(__file__, __name__, "step_flat", "obs, reward, mode", step.agent_step,
                       *_RECORDS)  # fmt: skip
act_flat = flat_entry(__file__, __name__, "act_flat", "obs, mode", step.agent_act, *_RECORDS)


def flat_records(*parts: tuple) -> tuple:
    """The arrays of ``parts`` (the records, in :data:`~.records.STEP_RECORDS` order): the flat
    entry points' arguments after the leading ones."""
    return tuple(a for p in parts for a in p)
