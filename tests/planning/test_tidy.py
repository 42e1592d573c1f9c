"""The tidy step after solving (planning/tidy.py): headings that do not swing, integral coordinates
where the data are integral, whichever solver; never at the cost of validity or of the objective."""

from __future__ import annotations

from dataclasses import replace

import pytest
from conftest import SEED_SPEC

from itmp_cli.check.verify import verify_plan
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.planning.tidy import criteria, integral_data, tidy_plan
from itmp_cli.spec import ast, parse_formula
from itmp_cli.world import parse_world

CHAIN = "GoTo(3000, -1500) U GoTo(3500, 3800) U GoTo(-3000, 4000) U GoHome"
"""A go-to chain round the seed's wall; any heading is as short on every leg."""


def _planned(text: str, world, **request) -> tuple[Planner, object]:
    planner = Planner(ast.Mission(parse_formula(text), "test.ltl"), world, Request(always_solve=True, **request))
    return planner, planner.plan()


def _turns(thetas: list[float]) -> int:
    return sum(a != b for a, b in zip(thetas, thetas[1:]))


@pytest.mark.parametrize("mission", [SEED_SPEC.read_text(), CHAIN])
def test_z3_headings_swing_before_the_tidy_and_not_after(seed_world, mission: str) -> None:
    planner, plan = _planned(mission, seed_world, solver="z3")
    solved = planner.chosen.encoding.trace(planner.chosen.result.values)  # Z3's own answer tends to turn on free legs
    # the seed's object is approached from heading 0, the start heading: nothing needs a turn
    assert [w.theta for w in plan.waypoints] == [0.0] * len(plan.waypoints)
    assert plan.verified and plan.values == pytest.approx({k: criteria(solved)[k] for k in plan.values})


def test_a_made_swing_is_tidied_away(seed_world) -> None:
    """Whatever a solver returns: headings 90 and 270 put on the seed plan's free legs home are taken out."""
    planner, plan = _planned(SEED_SPEC.read_text(), seed_world, solver="cpsat")
    swung = [replace(w, theta={6: 90.0, 7: 270.0}.get(w.k, w.theta)) for w in plan.waypoints]
    assert _turns([w.theta for w in swung]) == 3
    plan.waypoints = swung
    assert not verify_plan(planner.mission.formula, seed_world, plan.to_json(timing=False))  # the swing is valid
    assert [w.theta for w in tidy_plan(plan, planner.mission.formula, seed_world)] == [0.0] * len(swung)


def test_turns_a_pose_needs_are_kept(seed_world) -> None:
    world = parse_world(
        "workspace: {x: [-5000, 5000], y: [-2000, 4000]}\n"
        "robot: {start: [-4000, -2000], size: 600}\n"
        "objects: [{id: 1, position: [4000, -1000], approach: [180]}]\n"
    )
    for solver in ("z3", "highs"):
        _, plan = _planned("F PickUp[1] & F (theta = 90)", world, solver=solver)
        points = plan.waypoints
        pick = next(w.k for w in points if w.primitive == "PickUp")
        assert points[pick - 1].theta == 180.0  # facing the object from its one approach heading
        assert 90.0 in [w.theta for w in points]  # the mission's theta relation
        assert _turns([w.theta for w in points]) <= 3  # 0 -> 90 and -> 180, in some order, and no more than once back
        assert not verify_plan(parse_formula("F PickUp[1] & F (theta = 90)"), world, plan.to_json())


def _coordinates(plan) -> list[float]:
    values = []
    for w in plan.waypoints:
        values += [w.x, w.y, *(c for p in w.objects.values() for c in p), *(w.target or ())]
    return values


@pytest.mark.parametrize("solver", ["z3", "highs", "cbc", "cpsat"])
@pytest.mark.parametrize("mission", [SEED_SPEC.read_text(), CHAIN])
def test_integral_data_give_integral_coordinates_whichever_solver(seed_world, solver: str, mission: str) -> None:
    _, plan = _planned(mission, seed_world, solver=solver)
    assert all(float(c).is_integer() for c in _coordinates(plan)), [(w.x, w.y) for w in plan.waypoints]
    assert plan.verified and plan.objective_value == pytest.approx(criteria(plan.waypoints)[plan.objective_kind])


def test_a_pose_no_integer_can_hold_keeps_its_value(seed_world) -> None:
    """``x > 1000 & x < 1001`` holds at no integer x: that pose stays as solved, the others are rounded."""
    _, plan = _planned("F (x > 1000 & x < 1001) & F GoTo(dock)", seed_world, solver="z3")
    inside = [w for w in plan.waypoints if 1000 < w.x < 1001]
    assert len(inside) == 1  # where in (1000, 1001) is the solver's choice; no integer is allowed
    others = [w for w in plan.waypoints if w is not inside[0]]
    assert all(float(w.x).is_integer() and float(w.y).is_integer() for w in others), [(w.x, w.y) for w in plan.waypoints]
    assert plan.verified


@pytest.mark.parametrize(
    "world_text, formula, integral",
    [
        ("robot: {start: [0, 0], size: 600}", "F GoTo(100, 200)", True),
        ("robot: {start: [0, 0], size: 601}", "F GoTo(100, 200)", False),  # poses in front of objects at 300.5
        ("robot: {start: [0, 0.5], size: 600}", "F GoTo(100, 200)", False),
        ("robot: {start: [0, 0], size: 600}", "F x <= 100.5", False),
        ("robot: {start: [0, 0], size: 600}\nobjects: [{id: 1, position: [10, 10], approach: [45]}]", "F PickUp[1]", False),
    ],
)
def test_which_data_are_integral(world_text: str, formula: str, integral: bool) -> None:
    world = parse_world("workspace: {x: [-1000, 1000], y: [-1000, 1000]}\n" + world_text)
    assert integral_data(world, parse_formula(formula)) is integral
