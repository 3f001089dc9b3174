"""The command line's argument types and parser classes: every flag's value checked where it is
parsed, and an argument error said in one line, like every other error of the command."""

from __future__ import annotations

import argparse
from typing import NoReturn

from acquire_pymunk.experiments.config import MAX_RUNS, MAX_STEPS

__all__ = [
    "COUNT",
    "MAX_WATCH_STEPS",
    "MAX_WORKERS",
    "RUNS",
    "SEED",
    "Formatter",
    "Parser",
    "integer",
    "positive_number",
    "probability",
]


def integer(lo: int, hi: int):
    """An argparse type: an integer in [lo, hi]."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"{value} is not in [{lo:,}, {hi:,}]")
        return value

    parse.__name__ = "integer"
    return parse


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def positive_number(text: str) -> float:
    """An argparse type: a finite number > 0."""
    value = _number(text)
    if not 0.0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"{text} is not a positive finite number")
    return value


def probability(text: str) -> float:
    """An argparse type: a number in [0, 1]."""
    value = _number(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"{text} is not in [0, 1]")
    return value


COUNT = integer(1, MAX_STEPS)
"""Runs, steps and curve strides: the limits of an experiment's config, said the same way."""
RUNS = integer(1, MAX_RUNS)
"""Runs per agent."""
MAX_WATCH_STEPS = 1_000_000
"""``watch`` keeps every step's position and macro to draw them."""
SEED = integer(0, 2**63 - 1)
MAX_WORKERS = 1024


class Parser(argparse.ArgumentParser):
    """Argument errors as one line, like every other error of the command."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


class Formatter(argparse.HelpFormatter):
    """Each flag's default once: appended where the flag has one (and its help does not name
    it already); flags whose default comes from the preset say so in their help."""

    def __init__(self, prog: str) -> None:
        super().__init__(prog, max_help_position=32)

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            default in (None, False, argparse.SUPPRESS)
            or "default" in text
            or not action.option_strings
        ):
            return text
        return f"{text} (default: %(default)s)"
