"""The package version, read from the installed metadata: pyproject.toml is the one place it is written."""

from __future__ import annotations

from importlib import metadata

__all__ = ["package_version"]


def package_version() -> str:
    """The installed version of acquire_pymunk ("unknown" when run from an uninstalled tree)."""
    try:
        return metadata.version("acquire_pymunk")
    except metadata.PackageNotFoundError:  # pragma: no cover - depends on the install
        return "unknown"
