"""The baselines on the same learner: primitive actions only (the paper's), and the hand-coded
doorway macros (the earlier macro work's), both :class:`~acquire_pymunk.learning.agents.MacroQAgent`
with a fixed set of macros."""

from __future__ import annotations

import numpy as np

from acquire_pymunk.learning.agents import MacroQAgent
from acquire_pymunk.learning.config import LearningConfig
from acquire_pymunk.learning.subgoals import doorway_subgoals
from acquire_pymunk.learning.tiles import FeatureSpec
from acquire_pymunk.scenario import Scenario

__all__ = ["DoorwayMacroAgent", "PrimitiveQAgent"]


class PrimitiveQAgent(MacroQAgent):
    """Q-learning over the same features with primitive actions only (the paper's baseline),
    or Watkins's Q(λ) with ``trace_decay`` (``kernels.traces``)."""

    def __init__(
        self,
        scenario: Scenario,
        names: tuple[str, ...],
        n_primitives: int,
        config: LearningConfig | None = None,
        features: FeatureSpec | None = None,
        seed: int | np.random.SeedSequence = 0,
    ) -> None:
        # no macros: given features, the unused macro coding need not read the world's entries
        super().__init__(scenario, names, n_primitives, config, (), features, features, seed)


class DoorwayMacroAgent(MacroQAgent):
    """Macro Q-learning with one hand-coded doorway macro per room (the earlier macro work)."""

    def __init__(
        self,
        scenario: Scenario,
        names: tuple[str, ...],
        n_primitives: int,
        config: LearningConfig | None = None,
        features: FeatureSpec | None = None,
        macro_features_spec: FeatureSpec | None = None,
        seed: int | np.random.SeedSequence = 0,
    ) -> None:
        config = config or LearningConfig()
        subgoals = doorway_subgoals(
            scenario, tuple(names), config.doorway_radius, "room",
            config.doorway_macros,
        )  # fmt: skip
        super().__init__(
            scenario, names, n_primitives, config, subgoals, features, macro_features_spec, seed
        )
