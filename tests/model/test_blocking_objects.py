"""Objects that block (issue 13): an object with ``blocks: true`` is an obstacle of its footprint where it
lies, until it is picked up; it moves with the object's variables. Planned by the solvers, judged by
the checker, which tests every step exactly against every blocking object not carried."""

from __future__ import annotations

import copy

import pytest

from itmp_cli.check.verify import verify_plan
from itmp_cli.errors import WorldError
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import parse_formula
from itmp_cli.spec.ast import Mission
from itmp_cli.world import World, load_world

BOXES = {
    "workspace": {"x": [-1000, 5000], "y": [-2000, 2000]},
    "robot": {"start": [0, 0], "size": 200},
    "objects": [
        {"id": 1, "position": [2000, 0], "size": 400, "blocks": True, "approach": [180]},
        {"id": 2, "position": [3000, 1000], "size": 200, "blocks": True, "approach": [0]},
    ],
    "locations": {"goal": [4000, 0]},
}


def plan(text: str, data: dict = BOXES, **options):
    world = World.model_validate(data)
    return Planner(Mission(parse_formula(text)), world, Request(**options)).plan(), world


@pytest.mark.parametrize("solver", ["cpsat", "highs"])
def test_the_robot_goes_round_a_box(solver: str) -> None:
    """Box 1's footprint 400 plus half the robot, 100: a detour of 300 each way off the straight line.
    (It can only be taken from the far side, heading 180, so carrying it along saves nothing.)"""
    result, _ = plan("F GoTo(goal)", solver=solver)
    assert result.objective_value == pytest.approx(4600)
    without = copy.deepcopy(BOXES)
    without["objects"][0]["blocks"] = False
    assert plan("F GoTo(goal)", without, solver=solver)[0].objective_value == pytest.approx(4000)


def test_a_sized_object_is_held_with_the_robots_front_against_it() -> None:
    """Box 2 (side 200) faced from heading 0: the reference point 100 + 100 to its left."""
    result, _ = plan("F PickUp[2]", solver="cpsat")
    pick = next(w for w in result.waypoints if w.primitive == "PickUp")
    assert (pick.x, pick.y) == (pytest.approx(2800), pytest.approx(1000))


def test_a_moved_box_blocks_where_it_was_put() -> None:
    """Put box 2 on the straight way home, then go to the goal and home again: both legs go round it."""
    mission = "PickUp[2] U DropOff[2, (2000, 1500)] U GoTo(goal) U GoHome"
    result, world = plan(mission, solver="cpsat")
    data = result.to_json(timing=False)
    assert verify_plan(parse_formula(mission), world, data) == []
    # Teleport the robot straight through box 2's new place: the checker must object.
    bad = copy.deepcopy(data)
    last = bad["waypoints"][-1]
    bad["waypoints"].append(
        {**last, "k": last["k"] + 1, "primitive": "GoTo", "x": 2000.0, "y": 1900.0, "target": [2000.0, 1900.0]}
    )
    bad["waypoints"].append(
        {**last, "k": last["k"] + 2, "primitive": "GoTo", "x": 2000.0, "y": 1000.0, "target": [2000.0, 1000.0]}
    )
    bad["horizon"] = last["k"] + 2
    bad.pop("tasks", None)
    kinds = [v.kind for v in verify_plan(parse_formula(mission), world, bad)]
    assert "collision" in kinds


@pytest.mark.parametrize("solver", ["cpsat", "highs"])
def test_a_box_the_mission_does_not_name_stays_where_it_lies(solver: str) -> None:
    """The same box, facing the robot, not marked movable: the model never picks it up (docs/semantics.md,
    "Objects move when the mission asks"), so the robot goes round it, though carrying it would be shorter."""
    data = copy.deepcopy(BOXES)
    data["objects"][0]["approach"] = [0]
    result, _ = plan("F GoTo(goal)", data, solver=solver, always_solve=True)
    assert result.objective_value == pytest.approx(4600)
    assert "PickUp" not in [w.primitive for w in result.waypoints]


def test_a_box_in_the_way_may_be_carried_along() -> None:
    """From the near side (heading 0) the robot picks box 1 up and carries it to the goal: 4000, not 4600,
    though the mission never names the box: the world marks it movable."""
    data = copy.deepcopy(BOXES)
    data["objects"][0].update(approach=[0], movable=True)
    result, _ = plan("F GoTo(goal)", data, solver="cpsat")
    assert result.objective_value == pytest.approx(4000)
    assert "PickUp" in [w.primitive for w in result.waypoints]


def test_standing_on_a_box_is_a_collision() -> None:
    """The issue's "stands on box 2 while dropping box 3": a pose inside a blocking box is refused."""
    result, world = plan("F GoTo(goal)", solver="cpsat")
    data = result.to_json(timing=False)
    data["waypoints"][1].update(x=2000.0, y=0.0, target=[2000.0, 0.0])
    data.pop("tasks", None)
    messages = [v.message for v in verify_plan(parse_formula("F GoTo(goal)"), world, data)]
    assert any("runs into object 1, which blocks" in m for m in messages), messages


def test_blocking_needs_a_size_and_a_clear_start(tmp_path) -> None:
    text = "workspace: {x: [0, 10], y: [0, 10]}\nrobot: {start: [1, 1], size: 1}\nobjects:\n  - {id: 1, position: [5, 5], blocks: true}\n"
    (tmp_path / "w.yaml").write_text(text)
    with pytest.raises(WorldError, match="needs a size"):
        load_world(tmp_path / "w.yaml")
    (tmp_path / "w.yaml").write_text(text.replace("blocks: true", "blocks: true, size: 2").replace("[1, 1]", "[5, 4]"))
    with pytest.raises(WorldError, match="lies under the robot's start"):
        load_world(tmp_path / "w.yaml")


def test_the_seed_keeps_its_meaning() -> None:
    """Objects without a size or `blocks` are what they were: the seed plan is still 42500."""
    from conftest import SEED_SPEC, SEED_WORLD

    from itmp_cli.spec import load_formula

    world = load_world(SEED_WORLD)
    result = Planner(load_formula(SEED_SPEC), world, Request()).plan()
    assert result.objective_value == pytest.approx(42500)
