"""The closed set of classes an agent file may hold, and the fields each saved object keeps.

A class is named in a file by its exact name (``BandSubgoal``: unique in the set, so a class may
move between modules) and decoded only if that name is in :func:`saved_classes`; nothing is
imported or looked up by attribute. Each :class:`Saved` lists
its fields with their specs (``saving.specs``), how the object is rebuilt (``object``: its fields
set on a bare instance; ``init``: its constructor, which checks them; ``record``: a NamedTuple),
and its ``restore``: the checks of ``saving.checks``, which also rebuild what is derived (tile
coders, cluster grids, the compiled step's bindings) instead of reading it.
"""

from __future__ import annotations

import dataclasses
import functools
import types
import typing
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from acquire_pymunk.errors import ConfigError
from acquire_pymunk.saving.specs import (
    ANY_INT,
    BOOL,
    FLOAT,
    GENERATOR,
    PLAIN,
    STR,
    Arr,
    BitGen,
    Damaged,
    Int,
    Map,
    Obj,
    Opt,
    Seq,
    Spec,
    Str,
)

__all__ = ["Saved", "saved_classes"]

Build = Literal["object", "init", "record"]
I8, F8, B1, U8, U64 = ("<i8",), ("<f8",), ("|b1",), ("|u1",), ("<u8",)
NAME = Str(300)
COUNT = Int(0)


@dataclass(frozen=True)
class Saved:
    """How one class is saved and rebuilt (see the module)."""

    cls: type
    fields: dict[str, Spec]
    build: Build = "object"
    after: tuple[str, ...] = ()
    """With ``init``: fields set after the constructor (state it does not take)."""
    dump: Callable[[Any], dict] | None = None
    """The fields to save (default: the instance's attributes)."""
    restore: Callable[[Any, str], None] | None = None
    """Checks the rebuilt object (raising ``Damaged``) and rebuilds what is derived."""
    optional: tuple[str, ...] = ()
    """Fields a file may lack (one written before they existed): they are then None."""

    def state_of(self, v: Any) -> dict:
        """The fields of ``v`` to save."""
        if self.build == "record":
            return dict(zip(v._fields, v, strict=True))
        return self.dump(v) if self.dump else dict(vars(v))

    def decode(self, dec: Any, node: dict, where: str) -> Any:
        """The object of ``node``, its fields read against their specs, then restored."""
        v = node.get("v")
        names = list(self.fields)
        if self.build == "record":
            if not isinstance(v, list) or len(v) != len(names):
                raise Damaged(where, f"a {self.cls.__name__} of {len(names)} fields, not {v!r:.40}")
            items = [
                dec.read(x, self.fields[k], f"{where}.{k}") for k, x in zip(names, v, strict=True)
            ]
            obj = dec._keep(node, self.cls(*items))
        else:
            if isinstance(v, dict) and set(v) < set(names) <= set(v) | set(self.optional):
                v = {k: v.get(k) for k in names}  # an older file: its missing fields are None
            if not isinstance(v, dict) or set(v) != set(names):
                have = set(v) if isinstance(v, dict) else set()
                wrong = sorted(have - set(names)) + sorted(set(names) - have)
                raise Damaged(where, f"a {self.cls.__name__} whose fields differ from its class's "
                                     f"({', '.join(map(str, wrong[:4])) or v!r:.60})")  # fmt: skip
            if self.build == "object":
                obj = dec._keep(node, object.__new__(self.cls))
                for k in names:
                    object.__setattr__(obj, k, dec.read(v[k], self.fields[k], f"{where}.{k}"))
            else:
                values = {k: dec.read(v[k], self.fields[k], f"{where}.{k}") for k in names}
                obj = self._construct(values, where)
                dec._keep(node, obj)
        if self.restore is not None:
            self.restore(obj, where)
        return obj

    def _construct(self, values: dict, where: str) -> Any:
        init = {k: x for k, x in values.items() if k not in self.after}
        try:
            obj = self.cls(**init)
        except ConfigError as err:
            raise Damaged(where, f"{err}") from None
        for k in self.after:
            object.__setattr__(obj, k, values[k])
        return obj


def _spec_of(hint: Any, where: str) -> Spec:
    """The spec of a dataclass field's type hint."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is bool:
        return BOOL
    if hint is int:
        return ANY_INT
    if hint is float:
        return FLOAT
    if hint is str or origin is Literal:
        return STR
    if origin in (typing.Union, types.UnionType) and len(args) == 2 and type(None) in args:
        return Opt(_spec_of(next(a for a in args if a is not type(None)), where))
    if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
        return Seq("tuple", _spec_of(args[0], where))
    if dataclasses.is_dataclass(hint):
        return Obj((hint,))
    raise TypeError(f"{where}: no spec for the type {hint!r}")


def _dataclass(cls: type, after: dict[str, Spec] | None = None, **overrides: Any) -> Saved:
    """A dataclass, rebuilt by its constructor: specs from its type hints (or ``overrides``);
    ``after``, state it does not take, set after it."""
    restore = overrides.pop("restore", None)
    hints = typing.get_type_hints(cls)
    fields = {
        f.name: overrides.get(f.name) or _spec_of(hints[f.name], f"{cls.__name__}.{f.name}")
        for f in dataclasses.fields(cls)
    }
    fields.update(after or {})
    return Saved(cls, fields, "init", tuple(after or ()), restore=restore,
                 dump=lambda v: {k: getattr(v, k) for k in fields})  # fmt: skip


def _record(cls: type, specs: tuple[Arr, ...]) -> Saved:
    return Saved(cls, dict(zip(cls._fields, specs, strict=True)), "record")


def _bank_dump(b: Any) -> dict:
    """A ``MacroBank`` without its derived tables, its weights as ``(slots, features,
    primitives)`` (the rows it keeps side by side are its own layout, not the file's)."""
    state = {k: x for k, x in vars(b).items() if k not in ("by_entry", "subgoal_codes", "_rows")}
    state["_w"] = np.ascontiguousarray(b._w)
    return state


def _without(*names: str, flat: bool = False) -> Callable[[Any], dict]:
    """A ``dump`` leaving derived ``names`` out (rebuilt on load); with ``flat``, the compiled
    step's binding is kept only as whether there is one (``MacroQAgent._bound``)."""

    def dump(v: Any) -> dict:
        state = {k: x for k, x in vars(v).items() if k not in names}
        if flat:
            state["_flat"] = v._flat is not None
        return state

    return dump


@functools.cache
def saved_classes() -> dict[str, Saved]:
    """Every class an agent file may hold, by its name in the file (its own, e.g. ``MacroBank``)."""
    saved = [*_agents(), *_configs(), *_parts(), *_records()]
    out = {s.cls.__qualname__: s for s in saved}
    assert len(out) == len(saved), "a class name is in the closed set twice"
    return out


NAMES = Seq("tuple", NAME, 4096)
"""An observation's entry names."""


def _agents() -> list[Saved]:
    """The agent classes: the learners (their state records and binding) and the forager."""
    from acquire_pymunk.discovery.acquire import AcquireMacrosAgent
    from acquire_pymunk.discovery.config import DiscoveryConfig
    from acquire_pymunk.discovery.graph import ClusterGraph
    from acquire_pymunk.discovery.kmeans import AdaptiveKMeans
    from acquire_pymunk.discovery.peaks import PeakDetector, TrajectoryBuffer
    from acquire_pymunk.discovery.progress import Progress
    from acquire_pymunk.learning.agents import MacroQAgent
    from acquire_pymunk.learning.baselines import DoorwayMacroAgent, PrimitiveQAgent
    from acquire_pymunk.learning.config import LearningConfig
    from acquire_pymunk.learning.kernels import records as R
    from acquire_pymunk.learning.options import MacroBank, MacroRecord
    from acquire_pymunk.learning.rng import RandomStream
    from acquire_pymunk.learning.scripted import ScriptedForager
    from acquire_pymunk.learning.tiles import TileCoder
    from acquire_pymunk.learning.values import ActionValues
    from acquire_pymunk.saving import checks as C

    record = Obj((MacroRecord,))
    learner = {
        "config": Obj((LearningConfig,)), "names": NAMES, "n_primitives": Int(1, 256),
        "coder": Obj((TileCoder,)), "macro_coder": Obj((TileCoder,)), "q": Obj((ActionValues,)),
        "bank": Obj((MacroBank,)), "_settings": Obj((R.Settings,)), "_started": BOOL,
        "_state": Obj((R.State,)), "_forced": Seq("deque", COUNT), "_flat": BOOL,
        "_rng": Obj((RandomStream,)), "_frozen": ANY_INT, "_work": Obj((R.Workspace,)),
    }  # fmt: skip
    acquire = {
        "discovery": Obj((DiscoveryConfig,)), "kmeans": Obj((AdaptiveKMeans,)),
        "peaks": Obj((PeakDetector,)), "trajectories": Obj((TrajectoryBuffer,)),
        "_current": Seq("list", ANY_INT, 1), "current_cluster": ANY_INT,
        "_previous_cluster": ANY_INT, "_grid_version": ANY_INT, "dropped": Seq("list", record),
        "_banned": Seq("set", ANY_INT), "_ranges": Arr(F8, 1), "_eligible": Arr(B1, 1),
        "_progress": Map(ANY_INT, Obj((Progress,))), "_highs": Arr(F8, 1),
        "graph": Opt(Obj((ClusterGraph,))), **learner, "_control": GENERATOR,
    }  # fmt: skip
    agent_dump = _without("_no_acquire", flat=True)
    acquire_dump = _without("_no_acquire", "filter", "_cidx", "_cweight", "_band", "_room_pos",
                            flat=True)  # fmt: skip
    return [
        *(Saved(c, learner, dump=agent_dump, restore=C.learner)
          for c in (MacroQAgent, PrimitiveQAgent, DoorwayMacroAgent)),
        Saved(AcquireMacrosAgent, acquire, dump=acquire_dump, restore=C.acquire,
              optional=("graph",)),
        _dataclass(ScriptedForager, {"memory": Arr(I8, 1), "_started": BOOL}, bounds=Arr(F8, 2),
                   tour=Arr(I8, 2), names=NAMES, ahead_sonar=Opt(NAME),
                   macros=Seq("list", record, 0), restore=C.scripted),
    ]  # fmt: skip


def _configs() -> list[Saved]:
    """The configurations and specs, each rebuilt by its constructor (which checks it)."""
    from acquire_pymunk.discovery.config import DiscoveryConfig
    from acquire_pymunk.discovery.filters import AutoFilterConfig
    from acquire_pymunk.discovery.progress import Progress
    from acquire_pymunk.discovery.subgoals import ClusterSubgoal
    from acquire_pymunk.learning.config import LearningConfig
    from acquire_pymunk.learning.kernels import records as R
    from acquire_pymunk.learning.subgoals import BandSubgoal, DoorwaySubgoal
    from acquire_pymunk.learning.tiles import FeatureSpec, TileCoder, TilingSpec

    return [
        _dataclass(LearningConfig), _dataclass(DiscoveryConfig), _dataclass(AutoFilterConfig),
        _dataclass(TilingSpec, variables=Seq("tuple", NAME, 64),
                   resolutions=Seq("tuple", COUNT, 64), name=NAME, memory=Int(1, 2**40)),
        _dataclass(FeatureSpec, tilings=Seq("tuple", Obj((TilingSpec,)), 64),
                   ranges=Map(NAME, Seq("tuple", FLOAT, 2)), discrete=Map(NAME, Int(1, 2**20))),
        Saved(TileCoder, {"names": NAMES, "spec": Obj((FeatureSpec,))}, "init",
              dump=lambda v: {"names": v.names, "spec": v.spec}),
        _dataclass(DoorwaySubgoal, name=NAME),
        _dataclass(BandSubgoal, name=NAME, start_rooms=Seq("tuple", Int(0, R.MAX_ROOMS_SET))),
        _dataclass(ClusterSubgoal, name=NAME, current=Seq("list", ANY_INT, 1)),
        _dataclass(Progress),
    ]  # fmt: skip


def _parts() -> list[Saved]:
    """The learners' parts: values, macros, random stream, clusters, peaks, trajectories."""
    from acquire_pymunk.discovery.graph import ClusterGraph
    from acquire_pymunk.discovery.kmeans import AdaptiveKMeans
    from acquire_pymunk.discovery.peaks import PeakDetector, TrajectoryBuffer
    from acquire_pymunk.discovery.subgoals import ClusterSubgoal
    from acquire_pymunk.learning.kernels import records as R
    from acquire_pymunk.learning.options import MacroBank, MacroRecord
    from acquire_pymunk.learning.rng import RandomStream
    from acquire_pymunk.learning.subgoals import BandSubgoal, DoorwaySubgoal
    from acquire_pymunk.learning.values import ActionValues
    from acquire_pymunk.saving import checks as C

    subgoal = Obj((DoorwaySubgoal, BandSubgoal, ClusterSubgoal))
    record = Obj((MacroRecord,))
    return [
        Saved(ActionValues, {"n_active": Int(1, 4096), "initial_value": FLOAT, "_w": Arr(F8, 2),
                             "touched": Arr(U8, 1), "column_init": Arr(F8, 1), "_n": COUNT},
              restore=C.values),
        Saved(MacroBank, {"size": COUNT, "n_primitives": Int(1, 256), "n_active": Int(1, 4096),
                          "_w": Arr(F8, 3), "_used": COUNT,
                          "subgoals": Seq("list", subgoal, 10_000),
                          "records": Seq("list", record, 10_000), "stats": Obj((R.MacroStats,))},
              dump=_bank_dump, restore=C.bank),
        Saved(MacroRecord, {"name": NAME, "created_at": COUNT, "extra": Map(Str(64), PLAIN),
                            "_bank": Opt(Obj((MacroBank,))), "_slot": Int(-1),
                            "_own": Seq("list", PLAIN, 3)}, restore=C.record),
        Saved(RandomStream, {"raw": Arr(U64, 1), "state": Arr(I8, 1), "_bitgen": BitGen()},
              restore=C.stream),
        Saved(AdaptiveKMeans, {"dim": Int(1, 4096), "threshold": FLOAT, "grid_dims": Arr(I8, 1),
                               "_centres": Arr(F8, 2), "_counts": Arr(I8, 1), "n": COUNT,
                               "version": COUNT},
              dump=_without("inv_cell", "_head", "_links", "_q"), restore=C.kmeans),
        Saved(PeakDetector, {"threshold": FLOAT, "history": Arr(F8, 1)}, restore=C.peaks),
        Saved(ClusterGraph, {"keys": Arr(I8, 1), "refreshed_at": COUNT}, restore=C.graph),
        Saved(TrajectoryBuffer, {"k": Int(1, 100_000), "finished": Seq("deque", Arr(I8, 1)),
                                 "buffer": Arr(I8, 1), "length": Arr(I8, 1)},
              restore=C.trajectories),
    ]  # fmt: skip


def _records() -> list[Saved]:
    """The compiled step's records (NamedTuples of arrays)."""
    from acquire_pymunk.learning.kernels import records as R

    i, f, b = Arr(I8, 1), Arr(F8, 1), Arr(B1, 2)
    work = (i, i, i, i, i, f, Arr(F8, 2), b, i, i, f, Arr(I8, 3), Arr(F8, 2), Arr(I8, 2), b,
            Arr(F8, 2), Arr(I8, 2), f)  # fmt: skip
    return [
        _record(R.Settings, (i, f)), _record(R.State, (i, f)),
        _record(R.MacroStats, (Arr(I8, 2), Arr(F8, 2))), _record(R.Workspace, work),
    ]  # fmt: skip
