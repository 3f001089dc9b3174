"""Scenario files: loading, the bundled worlds, the n-room generator, and every kind of bad file."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path

import pytest

from acquire_pymunk import ScenarioError, bundled_scenarios, load_scenario, n_room_scenario
from acquire_pymunk.geometry import Segment
from acquire_pymunk.scenario import (
    RespawnRule,
    bundled_scenario_dir,
    scenario_from_dict,
    scenario_to_toml,
)

TWO_ROOMS = tomllib.loads((bundled_scenario_dir() / "two_rooms.toml").read_text())


def _block(x0: float, y0: float, x1: float, y1: float, **more: float) -> dict:
    return {"min": [float(x0), float(y0)], "max": [float(x1), float(y1)], **more}


def test_bundled_scenarios_are_present():
    assert {"two_rooms", "three_rooms", "four_rooms"} <= set(bundled_scenarios())


def test_two_rooms_is_the_papers_world(two_rooms):
    s = two_rooms
    assert [(r.min, r.max) for r in s.rooms] == [((0, 0), (10, 10)), ((10, 0), (20, 10))]
    assert s.door_openings[0].span == (3.5, 6.5)
    assert s.door_openings[0].coordinate == 10.0
    assert set(s.walls) == {
        Segment(0.0, 0.0, 20.0, 0.0),
        Segment(0.0, 10.0, 20.0, 10.0),
        Segment(0.0, 0.0, 0.0, 10.0),
        Segment(20.0, 0.0, 20.0, 10.0),
        Segment(10.0, 0.0, 10.0, 3.5),
        Segment(10.0, 6.5, 10.0, 10.0),
    }
    assert s.robot.start == (5.0, 1.0) and s.robot.heading == math.pi / 2
    assert s.robot.radius == 0.5
    assert s.food.start == (5.0, 5.0) and s.food.eat_radius == 2.0
    assert s.food.respawn is RespawnRule.ROOM_CENTRE
    assert s.dynamics.max_angular_speed == math.pi / 8
    assert s.sensors.sonar_names == ("sonar_0", "sonar_30", "sonar_-30", "sonar_-135", "sonar_135")


def test_four_rooms_is_a_grid_with_four_doors():
    s = load_scenario("four_rooms")
    assert s.n_rooms == 4 and s.n_doors == 4
    assert sorted(d.center for d in s.doors) == [(5, 10), (10, 5), (10, 15), (15, 10)]
    assert all(len(doors) == 2 for doors in s.room_doors)


@pytest.mark.parametrize("name,n,layout", [("three_rooms", 3, "row"), ("four_rooms", 4, "grid")])
def test_bundled_files_match_the_generator(name, n, layout):
    assert load_scenario(name) == n_room_scenario(n, layout, name=name)


def test_gaps_has_obstacles_whose_edges_are_walls():
    s = load_scenario("gaps")
    assert s.n_doors == 1 and s.doors[0].width == 10.0  # the halves are one hall
    assert [(o.min, o.max) for o in s.obstacles] == [
        ((8.0, 0.0), (8.5, 6.0)), ((8.0, 9.0), (8.5, 10.0)),
        ((11.5, 0.0), (12.0, 1.0)), ((11.5, 4.0), (12.0, 10.0)),
    ]  # fmt: skip
    assert set(s.walls[-16:]) == {e for o in s.obstacles for e in o.edges()}
    assert len(s.walls) == 20  # the hall's four sides, then each block's four edges
    assert not s.inside(8.25, 3.0) and s.inside(8.25, 7.5)  # in A's barrier; in its gap
    assert s.room_at(8.25, 3.0) == 0  # rooms are still rectangles; obstacles sit in them
    assert s.clearance(7.5, 3.0) == pytest.approx(0.5)
    assert "4 obstacles" in s.summary() and "obstacle 3 [11.5, 12] x [4, 10]" in s.summary()


def test_a_world_without_obstacles_writes_the_file_it_always_wrote(two_rooms):
    assert "obstacles" not in scenario_to_toml(two_rooms)


def test_round_trip_through_toml(tmp_path, scenario_name):
    s = load_scenario(scenario_name)
    path = s.save(tmp_path / "copy.toml")
    assert load_scenario(path) == s
    assert scenario_to_toml(load_scenario(path)) == scenario_to_toml(s)


@pytest.mark.parametrize("n", [2, 3, 5, 7, 9, 12])
@pytest.mark.parametrize("layout", ["row", "grid"])
def test_n_room_generator_builds_valid_connected_worlds(n, layout, tmp_path):
    s = n_room_scenario(n, layout)
    assert s.n_rooms == n
    # every shared wall gets a door: n-1 in a row, and a grid has its inner walls
    if layout == "row":
        assert s.n_doors == n - 1
    else:
        assert s.n_doors >= n - 1
    assert load_scenario(s.save(tmp_path / "w.toml")) == s


def test_room_lookup_keeps_the_previous_room_on_the_shared_wall(two_rooms):
    assert two_rooms.room_at(5.0, 5.0) == 0
    assert two_rooms.room_at(15.0, 5.0) == 1
    assert two_rooms.room_at(10.0, 5.0, previous=1) == 1
    assert two_rooms.room_at(10.0, 5.0, previous=0) == 0
    assert two_rooms.room_at(25.0, 5.0) is None


def test_unknown_bundled_name_lists_the_bundled_ones():
    with pytest.raises(ScenarioError, match="two_rooms"):
        load_scenario("no_such_world")


def test_invalid_toml_names_the_file(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text("name = \n")
    with pytest.raises(ScenarioError, match=r"broken\.toml.*not valid TOML"):
        load_scenario(bad)


def _write(tmp_path: Path, data: dict) -> Path:
    s = scenario_from_dict  # noqa: F841 - document that files go through the same path
    path = tmp_path / "bad_world.toml"
    lines = []
    for key, value in data.items():
        if not isinstance(value, list | dict):
            lines.append(f"{key} = {_toml(value)}")
    for key, value in data.items():
        if isinstance(value, list):
            for item in value:
                lines.append(f"[[{key}]]")
                lines += [f"{k} = {_toml(v)}" for k, v in item.items()]
        elif isinstance(value, dict):
            lines.append(f"[{key}]")
            lines += [f"{k} = {_toml(v)}" for k, v in value.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return repr(v)


def _set(data: dict, path: str, value) -> None:
    *parts, last = path.split(".")
    node = data
    for p in parts:
        node = node[int(p)] if isinstance(node, list) else node[p]
    if value is _DELETE:
        if isinstance(node, list):
            del node[int(last)]
        else:
            del node[last]
    elif isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value


_DELETE = object()

# (id, edits as (path, value), field expected in the message, text expected in the message)
BAD_CASES = [
    ("unknown-top-key", [("colour", "red")], "colour", "unknown key"),
    ("unknown-room-key", [("rooms.0.depth", 3.0)], "rooms[0].depth", "unknown key"),
    ("unknown-robot-key", [("robot.mass", 1.0)], "robot.mass", "unknown key"),
    ("wrong-type-point", [("rooms.0.min", "zero")], "rooms[0].min", "pair of numbers"),
    ("wrong-type-number", [("robot.radius", "big")], "robot.radius", "must be a number"),
    ("wrong-type-bool", [("food.eat_radius", True)], "food.eat_radius", "must be a number"),
    ("wrong-type-respawn", [("food.respawn", "nowhere")], "food.respawn", "must be one of"),
    ("food-rooms-not-names", [("food.rooms", "A")], "food.rooms", "list of room names"),
    ("food-rooms-twice", [("food.rooms", ["A", "A"])], "food.rooms", "names a room twice"),
    ("food-rooms-unknown", [("food.rooms", ["A", "Z"])], "food.rooms", "unknown room(s) ['Z']"),
    ("food-rooms-one", [("food.rooms", ["A"])], "food.rooms", "two rooms at least"),
    ("zero-room-size", [("rooms.1.max", [10.0, 10.0])], "rooms[1].max", "sizes are positive"),
    ("negative-room-size", [("rooms.0.max", [-5.0, 10.0])], "rooms[0].max", "sizes are positive"),
    ("negative-radius", [("robot.radius", -0.5)], "robot.radius", "positive"),
    ("zero-door-width", [("doors.0.width", 0.0)], "doors[0].width", "positive"),
    ("zero-sonar-range", [("sensors.sonar_range", 0.0)], "sensors.sonar_range", "positive"),
    ("door-sides-not-bool", [("sensors.door_sides", "yes")], "sensors.door_sides", "true or false"),
    ("overlapping-rooms", [("rooms.1.min", [9.0, 0.0])], "rooms[1]", "overlaps room 'A'"),
    ("door-off-wall", [("doors.0.center", [9.0, 5.0])], "doors[0].center", "not on the wall"),
    ("door-past-wall-end", [("doors.0.center", [10.0, 12.0])], "doors[0].center", "not on"),
    ("door-wider-than-wall", [("doors.0.width", 12.0)], "doors[0].width", "wider than its wall"),
    ("door-unknown-room", [("doors.0.rooms", ["A", "Z"])], "doors[0].rooms", "unknown room 'Z'"),
    ("door-too-narrow", [("doors.0.width", 0.8)], "doors[0].width", "cannot pass"),
    ("start-outside", [("robot.start", [25.0, 5.0])], "robot.start", "outside every room"),
    ("start-in-wall", [("robot.start", [5.0, 0.3])], "robot.start", "overlaps a wall"),
    ("start-on-door-jamb", [("robot.start", [10.0, 3.2])], "robot.start", "overlaps a wall"),
    ("food-outside", [("food.start", [30.0, 5.0])], "food.start", "outside the world"),
    ("speed-over-diameter", [("dynamics.max_speed", 1.5)], "dynamics.max_speed", "diameter"),
    ("heading-out-of-range", [("robot.heading", 7.0)], "robot.heading", "[0, 2π)"),
    (
        "bearing-out-of-range",
        [("sensors.sonar_bearings_deg", [0.0, 200.0])],
        "sensors.sonar_bearings_deg[1]",
        "(-180, 180]",
    ),
    (
        "zero-acceleration",
        [("dynamics.linear_accelerations", [0.0, 0.1])],
        "dynamics.linear_accelerations[0]",
        "zero is action 0",
    ),
    ("missing-room-key", [("rooms.0.max", _DELETE)], "rooms[0]", "missing required key"),
    ("no-doors", [("doors", [])], "doors", "not all connected"),
    ("one-room", [("rooms.1", _DELETE), ("doors", [])], "rooms", "at least two rooms"),
    ("same-room-twice", [("doors.0.rooms", ["A", "A"])], "doors[0].rooms", "different rooms"),
    ("duplicate-room-name", [("rooms.1.name", "A")], "rooms[1].name", "unique"),
    ("unknown-obstacle-key", [("obstacles", [_block(2, 2, 3, 3, height=1.0)])],
     "obstacles[0].height", "unknown key"),
    ("obstacle-inside-out", [("obstacles", [_block(3, 3, 2, 4)])], "obstacles[0].max",
     "sizes are positive"),
    ("obstacle-astride-rooms", [("obstacles", [_block(8, 1, 12, 2)])], "obstacles[0]",
     "inside one room"),
    ("obstacle-at-doorway", [("obstacles", [_block(8.5, 4, 9.5, 6)])], "obstacles[0]",
     "0.5 ft from the opening of doors[0]"),
    ("obstacle-on-room-centre", [("obstacles", [_block(14, 4, 16, 6)])], "obstacles[0]",
     "centre of room 'B'"),
    ("obstacle-with-random-food", [("obstacles", [_block(2, 2, 3, 3)]),
     ("food.respawn", "random_point")], "food.respawn", "cannot be used with obstacles"),
    ("food-in-obstacle", [("obstacles", [_block(2, 6, 4, 8)]), ("food.start", [3.0, 7.0])],
     "food.start", "inside an obstacle"),
    ("start-in-obstacle", [("obstacles", [_block(2, 6, 4, 8)]), ("robot.start", [3.0, 7.0])],
     "robot.start", "inside an obstacle"),
    ("obstacles-wall-off-the-food",  # a closed ring around room B's centre
     [("obstacles", [_block(13, 3, 17, 3.5), _block(13, 6.5, 17, 7), _block(13, 3.5, 13.5, 6.5),
                     _block(16.5, 3.5, 17, 6.5)])],
     "obstacles", "no path from robot.start to within eating distance of the centre of room 'B'"),
]  # fmt: skip


@pytest.mark.parametrize(
    "edits,field,text", [c[1:] for c in BAD_CASES], ids=[c[0] for c in BAD_CASES]
)
def test_bad_scenario_names_file_field_and_value(tmp_path, edits, field, text):
    data = copy.deepcopy(TWO_ROOMS)
    for path, value in edits:
        _set(data, path, value)
    path = _write(tmp_path, data)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    message = str(err.value)
    assert err.value.field == field, message
    assert str(path) in message
    assert f"{field} = " in message
    assert text in message
    if edits[0][1] is not _DELETE:
        assert repr(err.value.value)[:6] in message  # the value is shown


def test_door_between_rooms_that_share_no_wall():
    s = load_scenario("three_rooms")
    bad = [*s.doors, type(s.doors[0])(("A", "C"), (15.0, 5.0), 3.0)]
    with pytest.raises(ScenarioError, match=r"doors\[2\]\.rooms.*share no wall"):
        s.replace(doors=tuple(bad))


def test_disconnected_world_is_rejected():
    s = load_scenario("three_rooms")
    with pytest.raises(ScenarioError, match=r"not all connected.*'C'"):
        s.replace(doors=s.doors[:1])


def test_overlapping_doors_are_rejected(two_rooms):
    d = two_rooms.doors[0]
    with pytest.raises(ScenarioError, match="overlaps the opening"):
        two_rooms.replace(doors=(d, type(d)(d.rooms, (10.0, 6.0), 3.0)))


def test_n_room_generator_rejects_bad_arguments():
    with pytest.raises(ScenarioError, match="2 <= n <= 256"):
        n_room_scenario(1)
    with pytest.raises(ScenarioError, match="'row' or 'grid'"):
        n_room_scenario(3, layout="ring")  # type: ignore[arg-type]


def test_a_folder_named_like_a_bundled_world_does_not_hide_it(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "four_rooms").mkdir()  # e.g. an experiment folder run with --out four_rooms
    assert load_scenario("four_rooms").name == "four_rooms"
