"""One robot in a ``robots:`` list is a fleet of one: it plans as ``robot:`` does, with the same plan and the
same output in every format, and every command takes it (issue 27)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from conftest import ROOT, SEED_SPEC, SEED_WORLD, run_itmp

from itmp_cli.world import parse_world

PROBABILISTIC = ROOT / "specs" / "probabilistic"


def as_fleet_of_one(world: Path, folder: Path) -> Path:
    """The world file with its ``robot:`` written as a one-robot ``robots:`` list, id r1."""
    data = yaml.safe_load(world.read_text())
    data["robots"] = [{"id": "r1", **data.pop("robot")}]
    path = folder / f"{world.parent.name}-fleet.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_only_robot_of_a_list_is_the_robot() -> None:
    head = "workspace: {x: [0, 10], y: [0, 10]}\nrobots: [{id: a, start: [1, 1], size: 1}"
    one, two = parse_world(head + "]"), parse_world(head + ", {id: b, start: [8, 8], size: 1}]")
    assert one.robot is one.robots[0] is one.fleet[0] and one.robot.name == "a"
    assert two.robot is None and [r.name for r in two.robots] == ["a", "b"]


@pytest.mark.parametrize("fmt", ["table", "json", "csv", "nav2", "geojson"])
def test_the_seed_mission_plans_alike_in_every_format(tmp_path, fmt: str) -> None:
    fleet = as_fleet_of_one(SEED_WORLD, tmp_path)
    alone = run_itmp("plan", SEED_SPEC, SEED_WORLD, "--format", fmt, "--no-timing")
    listed = run_itmp("plan", SEED_SPEC, fleet, "--format", fmt, "--no-timing")
    assert listed.returncode == alone.returncode == 0, listed.stderr
    assert listed.stdout == alone.stdout
    if fmt == "json":
        assert json.loads(listed.stdout)["objective"]["value"] == 42500


def test_the_solver_plans_a_fleet_of_one_alike(tmp_path) -> None:
    fleet = as_fleet_of_one(SEED_WORLD, tmp_path)
    options = ("--format", "json", "--no-timing", "--solver", "highs", "--always-solve")
    alone, listed = run_itmp("plan", SEED_SPEC, SEED_WORLD, *options), run_itmp("plan", SEED_SPEC, fleet, *options)
    assert listed.returncode == 0 and listed.stdout == alone.stdout


def test_every_command_takes_a_fleet_of_one(tmp_path) -> None:
    fleet = as_fleet_of_one(SEED_WORLD, tmp_path)
    plan, picture = tmp_path / "plan.json", tmp_path / "plan.png"
    planned = run_itmp("plan", SEED_SPEC, fleet, "-f", "json", "-o", plan, "--plot", picture, "-q")
    assert planned.returncode == 0 and picture.stat().st_size > 0, planned.stderr
    assert run_itmp("check", SEED_SPEC, fleet).returncode == 0
    assert run_itmp("verify", SEED_SPEC, fleet, plan).returncode == 0
    assert run_itmp("verify", SEED_SPEC, SEED_WORLD, plan).returncode == 0  # the plan does not name the robot
    qualified = tmp_path / "qualified.ltl"
    qualified.write_text("PickUp[1]@r1 U DropOff[1, (-4000, 4000)]@r1 U GoHome@r1\n")
    assert run_itmp("plan", qualified, fleet, "-q").returncode == 0


def test_doors_and_deadlines_take_a_fleet_of_one(tmp_path) -> None:
    fleet = as_fleet_of_one(PROBABILISTIC / "world.yaml", tmp_path)
    mission, plan = PROBABILISTIC / "mission.ltl", tmp_path / "plan.json"
    alone = run_itmp("plan", mission, PROBABILISTIC / "world.yaml", "-f", "json", "--no-timing")
    listed = run_itmp("plan", mission, fleet, "-f", "json", "--no-timing", "-o", plan)
    assert listed.returncode == 0 and plan.read_text() == alone.stdout, listed.stderr
    simulated = run_itmp("simulate", mission, fleet, plan, "--runs", "200")
    assert simulated.returncode == 0 and "with fallbacks" in simulated.stdout, simulated.stderr
