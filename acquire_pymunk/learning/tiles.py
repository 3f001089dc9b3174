"""Tile coding (CMAC): tilings over named subsets of the observation, each hashed into its own memory.

A tiling quantises each of its variables into ``resolution`` tiles over the variable's range (values
outside the range are clipped to it), displaced by the tiling's own offset, a fraction of a tile per
variable. Discrete variables (room, flags) get one tile per value and no offset. The tiling's integer
coordinates form a mixed-radix code; when every code fits in the tiling's memory the code is the
index (no collisions); otherwise it is hashed (a fixed 64-bit mixer, the same in every process).
Exactly one feature per tiling is active, so a coder with ``n`` tilings has ``n`` active features.

>>> names = ("a", "b")
>>> coder = TileCoder(names, FeatureSpec(
...     tilings=(TilingSpec("ab", ("a", "b"), (4, 4), memory=100),),
...     ranges={"a": (0.0, 1.0), "b": (0.0, 1.0)}))
>>> coder.indices(np.array([0.1, 0.9])).tolist() == coder.indices(np.array([0.1, 0.9])).tolist()
True
>>> coder.n_active, coder.size
(1, 100)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.learning.kernels import records
from acquire_pymunk.learning.kernels.tiles import tile_indices

__all__ = ["FeatureSpec", "TileCoder", "TilingSpec"]

_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
_TILING_SALT = np.uint64(0x9E3779B97F4A7C15)


@dataclass(frozen=True)
class TilingSpec:
    """One tiling: which variables, how finely, and how much memory."""

    name: str
    """A label for messages and plots."""
    variables: tuple[str, ...]
    """Observation entries this tiling covers."""
    resolutions: tuple[int, ...]
    """Tiles per variable across its range (ignored for discrete variables)."""
    memory: int
    """Size of this tiling's hash memory (number of weights per action)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "variables", tuple(self.variables))
        object.__setattr__(self, "resolutions", tuple(self.resolutions))
        if not self.variables:
            raise ConfigError(f"tilings.{self.name}.variables", self.variables, "must not be empty")
        if len(self.resolutions) != len(self.variables):
            raise ConfigError(
                f"tilings.{self.name}.resolutions",
                self.resolutions,
                f"needs one resolution per variable ({len(self.variables)})",
            )
        if len(set(self.variables)) != len(self.variables):
            raise ConfigError(f"tilings.{self.name}.variables", self.variables, "has duplicates")
        for r in self.resolutions:
            if isinstance(r, bool) or not isinstance(r, int) or r < 1:
                raise ConfigError(
                    f"tilings.{self.name}.resolutions", self.resolutions, "must be integers >= 1"
                )
        if isinstance(self.memory, bool) or not isinstance(self.memory, int) or self.memory < 1:
            raise ConfigError(f"tilings.{self.name}.memory", self.memory, "must be an integer >= 1")


@dataclass(frozen=True)
class FeatureSpec:
    """A set of tilings and the ranges of the variables they use."""

    tilings: tuple[TilingSpec, ...]
    ranges: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    """``(low, high)`` per continuous variable; values outside are clipped."""
    discrete: Mapping[str, int] = field(default_factory=dict)
    """Number of values per discrete (integer-valued) variable: one tile each, no offset."""
    by_entry: bool = False
    """For a macros' coding: each macro's own values read only the tiling over its subgoal's
    entry (``MacroBank.tilings``), not the sum of every tiling."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "tilings", tuple(self.tilings))
        if not self.tilings:
            raise ConfigError("tilings", self.tilings, "needs at least one tiling")
        names = [t.name for t in self.tilings]
        if len(set(names)) != len(names):
            raise ConfigError("tilings", names, "tiling names must be unique")
        for var, (lo, hi) in self.ranges.items():
            if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
                raise ConfigError(f"ranges.{var}", (lo, hi), "must be finite with high > low")
        for var, n in self.discrete.items():
            if isinstance(n, bool) or not isinstance(n, int) or n < 1:
                raise ConfigError(f"discrete.{var}", n, "must be an integer >= 1")
        for t in self.tilings:
            for v in t.variables:
                if v not in self.ranges and v not in self.discrete:
                    raise ConfigError(
                        f"tilings.{t.name}.variables", v, "has no range (nor a discrete count)"
                    )

    @property
    def size(self) -> int:
        """Total number of features (sum of the memories)."""
        return sum(t.memory for t in self.tilings)


class TileCoder:
    """Maps an observation vector to the index of its active feature in every tiling.

    Args:
        names: observation entry names, in observation order.
        spec: the tilings and ranges.

    The coding itself is ``kernels.tiles.tile_indices``, which the agents' compiled step calls too.
    """

    def __init__(self, names: tuple[str, ...], spec: FeatureSpec) -> None:
        self.names = tuple(names)
        self.spec = spec
        position = {n: i for i, n in enumerate(self.names)}
        for t in spec.tilings:
            for v in t.variables:
                if v not in position:
                    raise ConfigError(
                        f"tilings.{t.name}.variables", v, f"is not an observation entry {names}"
                    )
        n_t = len(spec.tilings)
        n_v = max(len(t.variables) for t in spec.tilings)
        pad = len(self.names)  # index of a constant 0 appended to the observation
        self._gather = np.full((n_t, n_v), pad, dtype=np.intp)
        self._low = np.zeros((n_t, n_v))
        self._scale = np.zeros((n_t, n_v))  # tiles per unit; 0 on padding
        self._offset = np.zeros((n_t, n_v))
        self._top = np.zeros((n_t, n_v))  # largest coordinate
        self._stride = np.zeros((n_t, n_v), dtype=np.int64)
        self._exact = np.zeros(n_t, dtype=bool)
        self._memory = np.array([t.memory for t in spec.tilings], dtype=np.uint64)
        self._base = np.zeros(n_t, dtype=np.int64)
        self._salt = np.arange(1, n_t + 1, dtype=np.uint64) * _TILING_SALT
        base = 0
        for i, t in enumerate(spec.tilings):
            stride = 1
            for j, (v, res) in enumerate(zip(t.variables, t.resolutions, strict=True)):
                self._gather[i, j] = position[v]
                if v in spec.discrete:
                    count = spec.discrete[v]
                    self._low[i, j] = 0.0
                    self._scale[i, j] = 1.0
                    self._offset[i, j] = 0.0
                    self._top[i, j] = count - 1
                    levels = count
                else:
                    lo, hi = spec.ranges[v]
                    self._low[i, j] = lo
                    self._scale[i, j] = res / (hi - lo)
                    # a different displacement per tiling and variable (low-discrepancy sequence)
                    self._offset[i, j] = ((i + 1) * (2 * j + 1) * _GOLDEN) % 1.0
                    self._top[i, j] = res  # with an offset, coordinates run 0..res
                    levels = res + 1
                self._stride[i, j] = stride
                stride *= levels
                if stride > 2**62:
                    raise ConfigError(
                        f"tilings.{t.name}.resolutions", t.resolutions,
                        "too fine: its codes would pass 2**62 (fewer variables, or coarser)",
                    )  # fmt: skip
            self._exact[i] = stride <= t.memory
            self._base[i] = base
            base += t.memory
        self.size = base
        self.n_active = n_t

    def packed(self) -> records.Coding:
        """The coder's tables for the agents' compiled step."""
        return records.Coding(
            np.stack([self._low, self._scale, self._offset, self._top]),
            np.stack([self._gather.astype(np.int64), self._stride]),
            np.stack([self._exact.astype(np.int64), self._base]),
            np.stack([self._memory, self._salt]),
        )

    def indices(self, obs: np.ndarray) -> np.ndarray:
        """Global feature index per tiling (offset by the tiling's place in the full vector)."""
        return tile_indices(
            np.asarray(obs, dtype=np.float64), self._gather, self._low, self._scale,
            self._offset, self._top, self._stride, self._exact, self._memory, self._base,
            self._salt, np.empty(self.n_active, dtype=np.int64),
        )  # fmt: skip
