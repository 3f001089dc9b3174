"""The learning stack: tile coding, linear action values, macros as options, agents, the run loop."""

from acquire_pymunk.learning.agents import Agent, MacroQAgent
from acquire_pymunk.learning.baselines import DoorwayMacroAgent, PrimitiveQAgent
from acquire_pymunk.learning.config import PAPER_LEARNING, LearningConfig
from acquire_pymunk.learning.features import macro_features, main_features, paper_features
from acquire_pymunk.learning.options import MacroBank, MacroRecord
from acquire_pymunk.learning.rng import RandomStream
from acquire_pymunk.learning.run import RunRecord, run_agent
from acquire_pymunk.learning.scripted import ScriptedForager
from acquire_pymunk.learning.subgoals import (
    BandSubgoal,
    DoorwaySubgoal,
    Subgoal,
    SubgoalCode,
    doorway_subgoals,
)
from acquire_pymunk.learning.tiles import FeatureSpec, TileCoder, TilingSpec
from acquire_pymunk.learning.values import ActionValues

__all__ = [
    "PAPER_LEARNING",
    "ActionValues",
    "Agent",
    "BandSubgoal",
    "DoorwayMacroAgent",
    "DoorwaySubgoal",
    "FeatureSpec",
    "LearningConfig",
    "MacroBank",
    "MacroQAgent",
    "MacroRecord",
    "PrimitiveQAgent",
    "RandomStream",
    "RunRecord",
    "ScriptedForager",
    "Subgoal",
    "SubgoalCode",
    "TileCoder",
    "TilingSpec",
    "doorway_subgoals",
    "macro_features",
    "main_features",
    "paper_features",
    "run_agent",
]
