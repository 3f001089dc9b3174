"""Carrying a trained agent's macros into a new world (``run --init-from``).

What carries over, and why:

- **the macros' subgoals**, when they are bands of one observation entry (acQuire's default
  ``approach`` subgoals: ``door_distance`` within a band): the band is egocentric, so it means the
  same in any world. A subgoal learnt in one room is reached in the new world wherever the band
  holds, in any room (its room is dropped), and the macro may start wherever it does not hold.
  Cluster subgoals (the paper's) name clusters of the old world's k-means and do not carry; the
  hand-coded doorway macros are built for every world anyway.
- **the macros' own values** (their policies), mapped feature by feature: the macros' tiling
  codes the room, the door's distance and bearing, the speeds and the sonar ahead, and every
  variable but the room is quantised alike in every world; a carried macro's values in every room
  of the new world are those it learnt in its own room. Where the new world's tiling is hashed,
  a feature holding several codes takes their mean.
- **not the main values**: they code the room among all the world's features, and what a room is
  worth differs between worlds. The new agent's main values start afresh, the carried macros'
  columns like the primitives'.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.subgoals import BandSubgoal

__all__ = ["carry_macros"]


def carry_macros(source: Any, target: Any) -> int:
    """Add ``source``'s band macros to the fresh agent ``target`` (see the module docstring);
    the number carried.

    Raises:
        ConfigError: for a source that is not a learner with macros (a primitive or scripted
            agent), with macros that are not bands, or whose tilings differ from the target's.
    """
    from acquire_pymunk.learning.baselines import PrimitiveQAgent

    if not hasattr(source, "bank") or type(source) is PrimitiveQAgent:
        raise ConfigError("init_from", type(source).__name__, "holds no macros to carry")
    if not hasattr(target, "add_macro"):
        raise ConfigError("init_from", type(target).__name__, "this agent has no macros to carry")
    if not source.macros:  # nothing would carry: the run would be the fresh kind's, unsaid
        raise ConfigError("init_from", type(source).__name__, "holds no macros to carry (it has "
                          "found none yet)")  # fmt: skip
    for m, rec in enumerate(source.macros):
        if not isinstance(source.bank.subgoals[m], BandSubgoal):
            raise ConfigError("init_from", rec.name, "only band subgoals carry to a new world")
    _check_tilings(source.macro_coder, target.macro_coder)
    most = getattr(getattr(target, "discovery", None), "max_macros", None)
    carried = 0
    for m, rec in enumerate(source.macros):
        sg = source.bank.subgoals[m]
        if most is not None and target.n_macros >= most:
            break  # acQuire's max_macros
        name = source.names[sg.value_index]
        subgoal = BandSubgoal(f"carried-{sg.name}", target.names.index(name), sg.low, sg.high,
                              cluster=-1)  # fmt: skip
        t = target.add_macro(subgoal)
        target.bank.records[t].extra.update(carried_from=rec.name, room=-1)
        _copy_values(source, m, max(sg.room, 0), target, t)
        carried += 1
    target._flat = None
    return carried


def _copy_values(source: Any, m: int, room: int, target: Any, t: int) -> None:
    """Macro ``m``'s own values, in its room's codes, into macro ``t`` of ``target``."""
    tgt_features, src_features = feature_map(source.macro_coder, target.macro_coder, room)
    w = target.bank.w[t]
    total = np.zeros_like(w)
    counts = np.zeros(w.shape[0])
    np.add.at(total, tgt_features, source.bank.w[m][src_features])
    np.add.at(counts, tgt_features, 1.0)
    hit = counts > 0
    w[hit] = total[hit] / counts[hit, None]


def feature_map(source, target, room: int) -> tuple[np.ndarray, np.ndarray]:
    """For every code of ``target``'s tilings (TileCoder): its feature, and the feature of the same
    code in ``source`` with the room variable at ``room``.

    Raises:
        ConfigError: where the two tile their variables differently (other than the room's count).
    """
    tgt_out, src_out = [], []
    for i, names in enumerate(_check_tilings(source, target)):
        keep = [j for j, n in enumerate(names) if n != "room"]
        for attr in ("_low", "_scale", "_offset", "_top"):
            if not np.array_equal(getattr(target, attr)[i][keep], getattr(source, attr)[i][keep]):
                raise ConfigError("init_from", names, f"the worlds tile them differently ({attr})")
        tops = target._top[i, : len(names)].astype(int)
        codes = np.array(list(itertools.product(*(range(k + 1) for k in tops))), dtype=float)
        src_codes = codes.copy()
        for j, n in enumerate(names):
            if n == "room":
                src_codes[:, j] = room
        tgt_out.append(_features(target, i, codes))
        src_out.append(_features(source, i, src_codes))
    return np.concatenate(tgt_out), np.concatenate(src_out)


def _check_tilings(source, target) -> list[tuple[str, ...]]:
    """The variables of each tiling, the same in ``source`` and ``target`` (TileCoders).

    Raises:
        ConfigError: where they differ.
    """
    tilings = [t.variables for t in target.spec.tilings]
    if tilings != [t.variables for t in source.spec.tilings]:
        raise ConfigError("init_from", tilings, "the macros' tilings differ between the agents")
    return tilings


def _features(coder, i: int, digits: np.ndarray) -> np.ndarray:
    """The features of tiling ``i`` of observations whose variables quantise to ``digits``:
    each value sits mid-tile, and the coder itself codes it (one rule, its own)."""
    obs = np.zeros((len(digits), len(coder.names)))
    low, scale, offset = coder._low[i], coder._scale[i], coder._offset[i]
    for j, g in enumerate(coder._gather[i, : digits.shape[1]]):
        obs[:, g] = low[j] + (digits[:, j] + 0.5 - offset[j]) / scale[j]
    return np.array([coder.indices(o)[i] for o in obs], dtype=np.int64)
