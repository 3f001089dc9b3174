"""Scenario files: TOML reading (every error names the file and field), writing, bundled worlds."""

from __future__ import annotations

from dataclasses import fields
from importlib import resources
from pathlib import Path
from typing import Any

from acquire_pymunk._toml import parse_toml, toml_document
from acquire_pymunk.dynamics import DynamicsParams
from acquire_pymunk.errors import ConfigError, ScenarioError
from acquire_pymunk.scenario.food import MAX_PHASES, FoodPhase, FoodSpec
from acquire_pymunk.scenario.model import Scenario, _as_scenario_error
from acquire_pymunk.scenario.parts import Door, Obstacle, RobotSpec, Room, SensorSpec

__all__ = [
    "bundled_scenario_dir",
    "bundled_scenarios",
    "load_scenario",
    "scenario_from_dict",
    "scenario_to_toml",
]

_TOP_KEYS = {
    "name", "description", "rooms", "doors", "obstacles", "robot", "dynamics", "food", "sensors"
}  # fmt: skip
_TABLE_KEYS: dict[str, set[str]] = {
    "rooms": {"name", "min", "max"},
    "doors": {"rooms", "center", "width"},
    "obstacles": {"min", "max"},
    "robot": {f.name for f in fields(RobotSpec)},
    "dynamics": {f.name for f in fields(DynamicsParams)},
    "food": {f.name for f in fields(FoodSpec)},
    "food.phases": {f.name for f in fields(FoodPhase)},
    "sensors": {f.name for f in fields(SensorSpec)},
}


def _check_keys(table: object, path: str, allowed: set[str]) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise ConfigError(path, table, "must be a table")
    for key in table:
        if key not in allowed:
            raise ConfigError(
                f"{path}.{key}" if path else key,
                table[key],
                f"unknown key; expected one of {sorted(allowed)}",
            )
    return table


def _build(kind: type, table: dict[str, Any], path: str) -> Any:
    kwargs = dict(table)
    for key in ("sonar_bearings_deg", "linear_accelerations", "angular_accelerations", "rooms"):
        if key in kwargs and isinstance(kwargs[key], list):
            kwargs[key] = tuple(kwargs[key])
    try:
        return kind(**kwargs)
    except ConfigError as err:
        raise err.within(path) from None


def _phases(items: object) -> tuple[FoodPhase, ...]:
    """The food's schedule from its ``[[food.phases]]`` tables."""
    if not isinstance(items, list) or not items:
        raise ConfigError("food.phases", items, "must be an array of tables ([[food.phases]])")
    phases = []
    for i, item in enumerate(items[: MAX_PHASES + 1]):
        path = f"food.phases[{i}]"
        table = _check_keys(item, path, _TABLE_KEYS["food.phases"])
        missing = sorted(_TABLE_KEYS["food.phases"] - set(table))
        if missing:
            raise ConfigError(path, table, f"missing required key(s) {missing}")
        phases.append(_build(FoodPhase, table, path))
    return tuple(phases)


def scenario_from_dict(data: dict[str, Any], source: str | None = None) -> Scenario:
    """Build a scenario from the parsed contents of a TOML file.

    Args:
        data: the TOML document as a dict.
        source: the file it came from, for error messages.

    Raises:
        ScenarioError: naming the file, the field and the value at the first problem.
    """
    where = source or "<scenario>"
    try:
        _check_keys(data, "", _TOP_KEYS)
        name = data.get("name", Path(source).stem if source else "")
        if not isinstance(name, str) or not name:
            raise ConfigError("name", name, "must be a non-empty string")
        description = data.get("description", "")
        if not isinstance(description, str):
            raise ConfigError("description", description, "must be a string")
        rooms, doors, obstacles = [], [], []
        for key, kind, out in (
            ("rooms", Room, rooms), ("doors", Door, doors), ("obstacles", Obstacle, obstacles)
        ):  # fmt: skip
            items = data.get(key, None if key == "rooms" else [])
            if not isinstance(items, list) or (key == "rooms" and not items):
                raise ConfigError(key, items, f"must be an array of tables ([[{key}]] entries)")
            for i, item in enumerate(items):
                path = f"{key}[{i}]"
                table = _check_keys(item, path, _TABLE_KEYS[key])
                missing = sorted(_TABLE_KEYS[key] - set(table))
                if missing:
                    raise ConfigError(path, table, f"missing required key(s) {missing}")
                out.append(_build(kind, table, path))
        parts: dict[str, Any] = {}
        for key, kind in (
            ("robot", RobotSpec),
            ("dynamics", DynamicsParams),
            ("food", FoodSpec),
            ("sensors", SensorSpec),
        ):
            table = _check_keys(data.get(key, {}), key, _TABLE_KEYS[key])
            if key == "food" and "phases" in table:
                table = table | {"phases": _phases(table["phases"])}
            parts[key] = _build(kind, table, key)
        return Scenario(
            name=name,
            rooms=tuple(rooms),
            doors=tuple(doors),
            obstacles=tuple(obstacles),
            description=description,
            source=where,
            **parts,
        )
    except ConfigError as err:
        raise _as_scenario_error(err, where) from None


def bundled_scenario_dir() -> Path:
    """The folder of bundled scenario files (inside the wheel, or ``scenarios/`` in a checkout)."""
    packaged = resources.files("acquire_pymunk") / "scenarios"
    if packaged.is_dir():
        return Path(str(packaged))
    return Path(__file__).resolve().parents[2] / "scenarios"


def bundled_scenarios() -> list[str]:
    """Names of the bundled scenarios, sorted."""
    return sorted(p.stem for p in bundled_scenario_dir().glob("*.toml"))


def load_scenario(name_or_path: str | Path | Scenario) -> Scenario:
    """Load a bundled scenario by name, or a TOML file by path.

    Args:
        name_or_path: ``"two_rooms"``, ``"path/to/world.toml"`` or an already built scenario.

    Raises:
        ScenarioError: for an unknown name, an unreadable file or any invalid field.
    """
    if isinstance(name_or_path, Scenario):
        return name_or_path
    text = str(name_or_path)
    path = Path(text)
    if not (path.suffix == ".toml" or path.is_file() or "/" in text):
        path = bundled_scenario_dir() / f"{text}.toml"
        if not path.exists():
            raise ScenarioError(
                "", text, f"no bundled scenario {text!r}; bundled: {bundled_scenarios()}", text
            )
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise ScenarioError("", text, f"cannot read the file: {err.strerror}", str(path)) from None
    try:
        data = parse_toml(raw)
    except ValueError as err:
        raise ScenarioError("", text, str(err), str(path)) from None
    return scenario_from_dict(data, str(path))


def scenario_to_toml(s: Scenario) -> str:
    """Serialise a scenario to TOML (the inverse of :func:`load_scenario`)."""
    data: dict[str, Any] = {"name": s.name}
    if s.description:
        data["description"] = s.description
    data["rooms"] = [{"name": r.name, "min": r.min, "max": r.max} for r in s.rooms]
    data["doors"] = [{"rooms": d.rooms, "center": d.center, "width": d.width} for d in s.doors]
    if s.obstacles:  # a world without them writes the same file as before they existed
        data["obstacles"] = [{"min": o.min, "max": o.max} for o in s.obstacles]
    for key in ("robot", "dynamics", "food", "sensors"):
        part = getattr(s, key)
        data[key] = {f.name: getattr(part, f.name) for f in fields(part)}
    if not s.food.rooms:  # food in every room writes the same file as before the field existed
        del data["food"]["rooms"]
    if s.food.phases:
        data["food"]["phases"] = [{"steps": p.steps, "rooms": p.rooms} for p in s.food.phases]
    else:
        del data["food"]["phases"]
    return toml_document(data)
