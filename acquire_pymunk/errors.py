"""Errors for bad input: every message names the file, the field and the value.

>>> err = ConfigError("max", [0, -1], "sizes must be positive").within("rooms[1]").at("w.toml")
>>> print(err)
w.toml: rooms[1].max = [0, -1]: sizes must be positive
"""

from __future__ import annotations

__all__ = ["ConfigError", "RunError", "ScenarioError"]


class ConfigError(ValueError):
    """A bad value in a scenario or config.

    Args:
        field: dotted path of the field inside its file (``rooms[1].max``); empty for the whole file.
        value: the offending value.
        problem: what is wrong with it.
        source: the file (or the name of the object) it came from, if known.
    """

    def __init__(self, field: str, value: object, problem: str, source: str | None = None) -> None:
        self.field = field
        self.value = value
        self.problem = problem
        self.source = source
        super().__init__(self._message())

    def __reduce__(self) -> tuple:
        # the default rebuilds from ``args`` (the message alone); a worker process's error must
        # arrive in the parent whole
        return (type(self), (self.field, self.value, self.problem, self.source))

    def _message(self) -> str:
        where = f"{self.source}: " if self.source else ""
        if self.field:
            return f"{where}{self.field} = {_shown(self.value)}: {self.problem}"
        return f"{where}{self.problem}"

    def within(self, prefix: str) -> ConfigError:
        """The same error with ``prefix`` put before its field path."""
        field = f"{prefix}.{self.field}" if self.field else prefix
        if self.field.startswith("["):
            field = f"{prefix}{self.field}"
        return type(self)(field, self.value, self.problem, self.source)

    def at(self, source: str) -> ConfigError:
        """The same error, attributed to ``source`` (kept if it already has one)."""
        return type(self)(self.field, self.value, self.problem, self.source or source)


MAX_SHOWN = 80
"""The longest value an error message repeats (a value may be a 400-digit number)."""


def _shown(value: object) -> str:
    """``repr(value)`` on one line, cut to :data:`MAX_SHOWN` characters in the middle (a long
    path keeps its file name)."""
    text = repr(value)
    if len(text) <= MAX_SHOWN:
        return text
    head = (MAX_SHOWN - 1) // 3
    return f"{text[:head]}…{text[len(text) - (MAX_SHOWN - 1 - head) :]}"


class ScenarioError(ConfigError):
    """A bad scenario file or scenario object."""


class RunError(RuntimeError):
    """A run could not finish for a reason outside the configuration (a worker died); the
    message says which runs, and that the finished ones are kept."""
