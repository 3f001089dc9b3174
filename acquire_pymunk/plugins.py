"""Agent classes, kinds and filters from other installed packages, found by entry points.

A package adds to the registries by declaring, in its ``pyproject.toml``::

    [project.entry-points."acquire_pymunk.plugins"]
    mine = "my_package.acquire_plugin"

Loading the entry point imports that module (which calls ``register_agent_class``,
``register_agent`` or ``register_filter``); if it names a callable, the callable is called. The
registries load every plugin the first time a name is looked up, so the command line, a run and a
resumed folder all find them.
"""

from __future__ import annotations

import functools
import logging
from importlib.metadata import entry_points

__all__ = ["GROUP", "load_plugins", "plugin_errors"]

GROUP = "acquire_pymunk.plugins"
"""The entry-point group."""

log = logging.getLogger("acquire_pymunk")
_errors: dict[str, str] = {}


@functools.cache
def load_plugins() -> None:
    """Load every plugin once; one that fails is skipped with a warning (see :func:`plugin_errors`)."""
    for ep in entry_points(group=GROUP):
        try:
            obj = ep.load()
            if callable(obj):
                obj()
        except Exception as err:  # a broken plugin must not break the package
            _errors[ep.name] = f"{type(err).__name__}: {err}"
            log.warning("plugin %s (%s) failed to load: %s", ep.name, ep.value, _errors[ep.name])


def plugin_errors() -> dict[str, str]:
    """The plugins that failed to load, with why (for error messages)."""
    return dict(_errors)
