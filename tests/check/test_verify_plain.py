"""A plain trace (waypoints only) is checked like a full plan, with horizon, objectives and tasks recomputed;
what a plan says about itself and its waypoints contradict is a problem."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest
from conftest import SEED_SPEC, SEED_WORLD, run_itmp

from itmp_cli.check.verify import recomputed, verify_plan
from itmp_cli.spec.parser import parse_formula
from itmp_cli.world import load_world

DATA = Path(__file__).resolve().parents[1] / "data"
WORLD = load_world(SEED_WORLD)
MISSION = parse_formula(SEED_SPEC.read_text())
MINIMUM = ("k", "primitive", "x", "y", "theta")


def full_plan() -> dict[str, Any]:
    return json.loads((DATA / "seed_plan.json").read_text())


def plain(plan: dict[str, Any]) -> dict[str, Any]:
    """Only the waypoints, each with only what docs/output.md says a plain trace must give."""
    return {
        "waypoints": [
            {key: value for key, value in w.items() if key in MINIMUM or (key == "object" and value is not None)}
            for w in plan["waypoints"]
        ]
    }


def test_a_plain_trace_of_the_seed_plan_is_valid_and_its_numbers_are_recomputed() -> None:
    trace = plain(full_plan())
    assert set(trace["waypoints"][2]) == {"k", "primitive", "x", "y", "theta", "object"}  # the PickUp
    assert verify_plan(MISSION, WORLD, trace) == []
    derived = recomputed(MISSION, WORLD, trace)
    assert derived["horizon"] == 8
    assert derived["objective"]["manhattan"] == 42500.0 == full_plan()["objective"]["value"]
    assert derived["objective"]["waypoints"] == 6.0
    assert derived["tasks"] == full_plan()["tasks"]


def test_a_plain_trace_is_checked_as_strictly_as_a_plan() -> None:
    slides = plain(json.loads((DATA / "slides_cplex_plan.json").read_text()))
    assert any(v.kind == "collision" and "wall" in v.message for v in verify_plan(MISSION, WORLD, slides))
    early = plain(full_plan())
    early["waypoints"][1]["x"] = 3000.0  # the PickUp at k=2 is then not in front of the object
    messages = [v.message for v in verify_plan(MISSION, WORLD, early)]
    assert any("is not posed in front of object 1" in m for m in messages), messages


def test_what_a_plain_trace_leaves_out_is_derived_from_the_primitives() -> None:
    trace = plain(full_plan())
    trace["waypoints"][4]["x"] += 1000.0  # carry the object 1000 further: it follows the robot
    trace["waypoints"][5]["x"] += 1000.0
    trace["waypoints"][6]["x"] += 1000.0
    violations = verify_plan(parse_formula("PickUp[1] U DropOff[1] U GoHome"), WORLD, trace)
    assert violations == []
    spec_violations = [v for v in verify_plan(MISSION, WORLD, trace) if v.kind == "spec"]
    assert len(spec_violations) == 1  # dropped 1000 off the dock, as the derived position says


def test_what_a_plain_trace_gives_is_checked_against_the_primitives() -> None:
    trace = plain(full_plan())
    trace["waypoints"][1]["carrying"] = 1  # holding the object before picking it up
    messages = [v.message for v in verify_plan(MISSION, WORLD, trace)]
    assert any("step 0 -> 1 (GoTo) changes what the robot holds" in m for m in messages), messages


@pytest.mark.parametrize(
    "edit, fragment",
    [
        (lambda p: p.update(horizon=9), "the plan says horizon 9 but has 9 waypoints (0..8)"),
        (lambda p: p.update(horizon=7), "the plan says horizon 7 but has 9 waypoints (0..8)"),
        (lambda p: p["objective"].update(bound=50000.0), "the plan says no plan has manhattan below 50000, but its own is 42500"),
        (lambda p: p["objective"].update(value=40000.0), "the plan reports manhattan 40000 but its waypoints give 42500"),
    ],
)
def test_metadata_that_contradicts_the_waypoints_is_a_problem(edit, fragment: str) -> None:
    plan = copy.deepcopy(full_plan())
    plan.pop("tasks")
    edit(plan)
    messages = [v.message for v in verify_plan(MISSION, WORLD, plan)]
    assert fragment in messages, messages


def test_metadata_that_agrees_is_no_problem() -> None:
    plan = full_plan()
    plan["objective"]["bound"] = 42500.0
    plan["optimality"] = "global"
    assert verify_plan(MISSION, WORLD, plan) == []
    plan["objective"]["bound"] = 40000.0
    plan["optimality"] = "horizon"  # optimal for its horizon only: a lower bound below the value says nothing wrong
    assert verify_plan(MISSION, WORLD, plan) == []


def test_verify_prints_what_it_recomputed(tmp_path: Path) -> None:
    path = tmp_path / "trace.json"
    path.write_text(json.dumps(plain(full_plan())))
    done = run_itmp("verify", SEED_SPEC, SEED_WORLD, path)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == f"{path}: valid"
    assert lines[1:] == [
        "horizon    8",
        "manhattan  42500",
        "euclidean  40503.554",
        "waypoints  6 (GoTo steps)",
        "tasks      PickUp[1] @ 2, DropOff[1, (-4000, 4000)] @ 5, GoHome @ 8",
    ]


def test_verify_of_a_lying_plan_exits_4(tmp_path: Path) -> None:
    plan = full_plan()
    plan["horizon"] = 5
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(plan))
    done = run_itmp("verify", SEED_SPEC, SEED_WORLD, path)
    assert done.returncode == 4
    assert "plan: the plan says horizon 5 but has 9 waypoints (0..8)" in done.stderr and done.stdout == ""
