"""World files: the seed loads, and every kind of bad input is rejected naming its field and line."""

from __future__ import annotations

import re

import pytest
from conftest import SEED_WORLD

from itmp_cli.errors import WorldError
from itmp_cli.world import parse_world, pose_offset

SEED = SEED_WORLD.read_text()


def test_seed_world(seed_world) -> None:
    assert seed_world.workspace.x.lo == -5000 and seed_world.workspace.y.hi == 4000
    assert seed_world.robot.home_point == (-4000, -2000) and seed_world.robot.clearance == 300
    assert seed_world.object(1).approach == (0.0,)
    ((name, wall),) = seed_world.inflated_obstacles()
    assert name == "wall" and (wall.x.lo, wall.x.hi, wall.y.lo, wall.y.hi) == (-5300, 3250, 350, 3450)
    assert seed_world.headings() == (0.0, 90.0, 180.0, 270.0)


def test_defaults() -> None:
    w = parse_world(
        "workspace: {x: [0, 10], y: [0, 10]}\nrobot: {start: [1, 1], size: 2}\nobjects: [{id: 3, position: [5, 5]}]\n"
    )
    assert w.robot.heading == 0 and w.robot.home_point == (1, 1)
    assert w.object(3).approach == (0.0, 90.0, 180.0, 270.0)
    assert w.obstacles == () and w.locations == {} and w.regions == {}


def test_headings_normalised() -> None:
    w = parse_world(
        "workspace: {x: [0, 10], y: [0, 10]}\nrobot: {start: [1, 1], size: 2, heading: -90}\n"
        "objects: [{id: 1, position: [5, 5], approach: [450, -180]}]\n"
    )
    assert w.object(1).approach == (90.0, 180.0)
    assert w.headings() == (0.0, 90.0, 180.0, 270.0)


def test_pose_offset_is_exact_on_the_axes() -> None:
    assert pose_offset(600, 0) == (300, 0)
    assert pose_offset(600, 90) == (0, 300)
    assert pose_offset(600, 180) == (-300, 0)
    assert pose_offset(600, 270) == (0, -300)


@pytest.mark.parametrize(
    "old, new, line, fragment",
    [
        ("{x: [-5000, 5000]", "{x: [5000, -5000]", 1, "workspace.x: inverted or empty interval"),
        ("size: 600", "size: 600\n  colour: red", 7, "robot: unknown key 'colour'"),
        ("start: [-4000, -2000]", "start: [0, 2000]", 3, "robot.start: (0, 2000) lies inside obstacle 'wall'"),
        ("start: [-4000, -2000]", "start: [-6000, -2000]", 3, "robot.start: (-6000, -2000) lies outside the workspace"),
        ("home: [-4000, -2000]", "home: [9000, 0]", 5, "robot.home: (9000, 0) lies outside the workspace"),
        ("[4000, -1000]", "[.nan, -1000]", 8, "objects[0].position[0]: expected a finite number, got .nan"),
        ("[4000, -1000]", "[.inf, -1000]", 8, "finite number"),
        ("size: 600", "size: -1", 6, "robot.size: must be above 0, got -1"),
        ("approach: [0]", "approach: []", 8, "at least one approach heading"),
        ("{dock: [-4000, 4000]}", "{dock: [-4000, 4000], dock: [0, 0]}", 11, "duplicate key 'dock'"),
        ("{dock: [-4000, 4000]}", "{home: [-4000, 4000]}", 11, "reserved for the robot's home"),
        ("  - {name: wall,", "  - {name: wall, x: [0, 1], y: [0, 1]}\n  - {name: wall,", 11, "duplicate obstacle name 'wall'"),
        ("  - {id: 1,", "  - {id: 1, position: [0, 0]}\n  - {id: 1,", 9, "duplicate object id 1"),
        ("y: [650, 3150]", "y: [650]", 10, "obstacles[0].y"),
        ("workspace:", "workspace: [", 2, "invalid YAML"),
    ],
)
def test_bad_worlds_name_field_and_line(old: str, new: str, line: int, fragment: str) -> None:
    assert old in SEED
    with pytest.raises(WorldError) as info:
        parse_world(SEED.replace(old, new, 1), "w.yaml")
    message = str(info.value)
    assert fragment in message
    assert message.startswith(f"w.yaml:{line}:")


def test_top_level_must_be_a_mapping() -> None:
    with pytest.raises(WorldError, match="a world file is a mapping"):
        parse_world("- 1\n- 2\n", "w.yaml")


def test_yaml_is_loaded_safely() -> None:
    with pytest.raises(WorldError, match="invalid YAML"):
        parse_world("workspace: !!python/object/apply:os.system ['true']\n", "w.yaml")


def test_unknown_key_points_at_the_key_and_suggests() -> None:
    with pytest.raises(WorldError) as info:
        parse_world(SEED.replace("locations:", "locatoins:"), "w.yaml")
    assert str(info.value).startswith("w.yaml:11:1: (top level): unknown key 'locatoins' (did you mean 'locations'?)")


def test_a_misspelt_required_key_is_reported_as_the_unknown_key() -> None:
    # the typo also leaves robot.start missing; the typo is the cause, so it is what the message names
    with pytest.raises(WorldError) as info:
        parse_world("workspace: {x: [0, 10], y: [0, 10]}\nrobot: {strat: [1, 1], size: 1}\n", "w.yaml")
    assert str(info.value).startswith("w.yaml:2:9: robot: unknown key 'strat' (did you mean 'start'?)")


@pytest.mark.parametrize(
    "extra, message, line",
    [
        ("locations: {? [1, 2] : [0, 0]}", "a key must be a name or a number, not a list, a set or a mapping", 3),
        ("size_of: " + "[" * 600 + "]" * 600, "nested more than 64 levels deep", 3),
        ("locations: {p: [" + "9" * 5000 + ", 0]}", "the integer has 5000 digits", 3),
        ("locations: {p: 2001-13-45}", "cannot read this value: month must be in 1..12", 3),
        ("locations: {p: [0, !!set 4000]}", "expected a mapping node, but found scalar", 3),  # found by the fuzz test
        ("!!set   size: 600", "a key must be a name or a number, not a list, a set or a mapping", 3),  # likewise
    ],
)
def test_yaml_that_once_broke_the_loader_is_a_world_error(extra: str, message: str, line: int) -> None:
    # Regression (issue 14): unhashable keys, deep nesting and huge integers ended as "internal error".
    text = "workspace: {x: [0, 10], y: [0, 10]}\nrobot: {start: [1, 1], size: 1}\n" + extra + "\n"
    with pytest.raises(WorldError, match=message) as info:
        parse_world(text, "w.yaml")
    assert info.value.location.line == line


@pytest.mark.parametrize(
    "robot, message",
    [
        ("{start: [1, 1], size: true}", "robot.size: expected a number, got true"),
        ("{start: [1, 1], size: '600'}", "robot.size: expected a number, got '600' (text in quotes)"),
        ("{start: [false, true], size: 1}", "robot.start[0]: expected a number, got false"),
        ("{start: !!set {1, 2}, size: 1}", "a point is a list [x, y]; a set has no order"),
    ],
)
def test_numbers_are_numbers(robot: str, message: str) -> None:
    # Regression (issue 14, item 6): booleans and strings were read as numbers, a set as a point.
    with pytest.raises(WorldError, match=re.escape(message)):
        parse_world(f"workspace: {{x: [0, 10], y: [0, 10]}}\nrobot: {robot}\n")


def test_an_object_id_is_an_integer_not_a_boolean() -> None:
    with pytest.raises(WorldError, match="objects\\[0\\].id: expected a whole number, got true"):
        parse_world(
            "workspace: {x: [0, 10], y: [0, 10]}\nrobot: {start: [1, 1], size: 1}\nobjects: [{id: true, position: [3, 3]}]\n"
        )
