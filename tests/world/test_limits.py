"""The numbers a world may hold and the ids it may give (docs/semantics.md, "Tolerance"): enforced at load,
with the field, the limit and what to do; every world the loader accepts is planned without a fault."""

from __future__ import annotations

import json
import re

import pytest
from conftest import SEED_SPEC, SEED_WORLD, run_itmp

from itmp_cli.check.trace import TOLERANCE
from itmp_cli.errors import WorldError
from itmp_cli.world import parse_world
from itmp_cli.world.shapes import MAX_COORDINATE, MIN_FEATURE

SEED = SEED_WORLD.read_text()
HEAD = "workspace: {x: [0, 10], y: [0, 10]}\n"


def widened(half: str) -> str:
    """The seed world with its workspace widened to ±half (obstacles, regions and poses unchanged)."""
    return re.sub(r"workspace: .*", f"workspace: {{x: [-{half}, {half}], y: [-{half}, {half}]}}", SEED, count=1)


def test_the_smallest_feature_is_twice_the_checkers_tolerance() -> None:
    assert MIN_FEATURE == 2 * TOLERANCE


@pytest.mark.parametrize("half", ["50000000000000", "500000000000000", "1000001"])
def test_a_workspace_beyond_the_limit_is_an_input_error(tmp_path, half: str) -> None:
    (tmp_path / "w.yaml").write_text(widened(half))
    (tmp_path / "m.ltl").write_text("F GoTo(dock) & G !in(zone)\n")
    done = run_itmp("plan", tmp_path / "m.ltl", tmp_path / "w.yaml")
    assert done.returncode == 2, done.stderr
    assert "w.yaml:1:16: workspace.x[0]: " in done.stderr and f"beyond ±{MAX_COORDINATE:g}" in done.stderr
    assert "larger units (metres instead of millimetres)" in done.stderr and "internal error" not in done.stderr


@pytest.mark.parametrize("options", [[], ["--solver", "highs", "--always-solve"], ["--solver", "z3", "--always-solve"]])
def test_a_workspace_at_the_limit_is_planned(tmp_path, options: list[str]) -> None:
    (tmp_path / "w.yaml").write_text(widened("1000000"))
    (tmp_path / "m.ltl").write_text("F GoTo(dock) & G !in(zone)\n")
    done = run_itmp("plan", tmp_path / "m.ltl", tmp_path / "w.yaml", "-f", "json", "-q", *options)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["objective"]["value"] == 8600


def test_cbc_is_refused_numbers_its_answers_cannot_carry(tmp_path) -> None:
    """CBC's answer comes back with 8 significant digits: past 10^5 the plan's 3 decimals are not held."""
    (tmp_path / "w.yaml").write_text(widened("500000"))
    (tmp_path / "m.ltl").write_text("F GoTo(dock)\n")
    done = run_itmp("plan", tmp_path / "m.ltl", tmp_path / "w.yaml", "--solver", "cbc", "--always-solve")
    assert done.returncode == 2 and "CBC returns its answer to 8 significant digits" in done.stderr
    assert "use --solver highs or auto, or give the world in larger units" in done.stderr


@pytest.mark.parametrize(
    "text, where, message",
    [
        (HEAD + "robot: {start: [1, 1], size: 0.01}", "robot.size", "0.01 is below 0.02, the smallest size"),
        (HEAD + "robot: {start: [1, 1], size: 2000000}", "robot.size", "2e+06 lies beyond ±1e+06"),
        (HEAD + "robot: {start: [1, 1], size: 1, margin: 1.0e+7}", "robot.margin", "1e+07 lies beyond ±1e+06"),
        (
            HEAD + "robot: {start: [1, 1], size: 1}\nobstacles: [{x: [5, 5.01], y: [0, 1]}]",
            "obstacles[0].x",
            "narrower than 0.02",
        ),
        (HEAD + "robot: {start: [1, 1], size: 1}\nlocations: {far: [1, -3.0e+6]}", "locations.far[1]", "-3e+06 lies beyond"),
        (
            HEAD + "robot: {start: [1, 1], size: 1}\nobstacles: [{polygon: [[5, 5], [6, 5], [5, 2000000]]}]",
            "obstacles[0].polygon[2][1]",
            "2e+06 lies beyond",
        ),
    ],
)
def test_numbers_beyond_the_limits_name_the_field_the_limit_and_the_units(text: str, where: str, message: str) -> None:
    with pytest.raises(WorldError) as info:
        parse_world(text, "w.yaml")
    assert f": {where}: " in str(info.value) and message in str(info.value)
    assert "units" in str(info.value) and 'docs/semantics.md, "Tolerance"' in str(info.value)


def test_headings_are_not_coordinates() -> None:
    world = parse_world(HEAD + "robot: {start: [1, 1], size: 1, heading: 3600000090}")
    assert world.robot is not None and world.robot.heading == 3600000090


def test_shapes_derived_from_a_world_may_pass_the_limit() -> None:
    """Walls and inflated obstacles lie beyond the workspace: the limits are the file's, not the shapes'."""
    world = parse_world("workspace: {x: [-1000000, 1000000], y: [0, 10], walls: true}\nrobot: {start: [1, 5], size: 4}")
    assert min(r.x.lo for _, r in world.inflated_obstacles()) < -MAX_COORDINATE


def test_a_margin_beyond_the_limit_is_refused(tmp_path) -> None:
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, "--margin", "1e12")
    assert done.returncode == 2 and "with --margin 1e+12: 1e+12 lies beyond ±1e+06" in done.stderr


# ---------------------------------------------------------------- ids


def test_an_object_id_past_18_digits_is_refused_however_it_is_written() -> None:
    with pytest.raises(WorldError) as info:
        parse_world(SEED.replace("{id: 1, position", "{id: 0x10000000000000000, position"), "w.yaml")
    assert "w.yaml:8:10: objects[0].id: an object id is a whole number from 0 to 999999999999999999" in str(info.value)


@pytest.mark.parametrize("written, key", [("999999999999999999", "999999999999999999"), ("0x10", "16"), ("1_000", "1000")])
def test_what_the_planner_writes_its_reader_reads(tmp_path, written: str, key: str) -> None:
    (tmp_path / "w.yaml").write_text(SEED.replace("{id: 1, position", f"{{id: {written}, position"))
    (tmp_path / "m.ltl").write_text(SEED_SPEC.read_text().replace("[1", f"[{key}"))
    planned = run_itmp("plan", tmp_path / "m.ltl", tmp_path / "w.yaml", "-f", "json", "-o", tmp_path / "p.json", "-q")
    assert planned.returncode == 0, planned.stderr
    assert list(json.loads((tmp_path / "p.json").read_text())["waypoints"][0]["objects"]) == [key]
    checked = run_itmp("verify", tmp_path / "m.ltl", tmp_path / "w.yaml", tmp_path / "p.json")
    assert checked.returncode == 0, checked.stderr


@pytest.mark.parametrize(
    "field, text, message",
    [
        ("locations", "locations: {'my dock': [2, 2]}", "3:13: locations.my dock: a location's name is a word"),
        ("locations", "locations: {5: [2, 2]}", "3:13: locations: a key of locations is a name, got 5"),
        ("regions", "regions: {2z: {x: [2, 3], y: [2, 3]}}", "3:11: regions.2z: a region's name is a word"),
        ("robots", "robots: [{id: r-1, start: [1, 1], size: 1}]", "robots[0].id: a robot id is a word"),
        ("objects", "objects: [{id: 1, name: 'a box', position: [5, 5]}]", "objects[0].name: an object's name is a word"),
    ],
)
def test_every_name_a_mission_uses_keeps_one_rule(field: str, text: str, message: str) -> None:
    robot = "" if field == "robots" else "robot: {start: [1, 1], size: 1}\n"
    with pytest.raises(WorldError) as info:
        parse_world(HEAD + robot + text + "\n", "w.yaml")
    assert message in str(info.value)
