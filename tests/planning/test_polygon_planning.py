"""Planning round convex polygons: the MILP and SMT back ends agree, CP-SAT takes an axis-aligned polygon
as it takes the same rectangle and declines a slanted edge, the plan passes ``itmp verify``, and the
bound the planner claims is never above a plan the solver finds at a larger horizon."""

from __future__ import annotations

import json

import pytest
from conftest import ROOT, run_itmp

from itmp_cli.errors import SolverError
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import parse_formula
from itmp_cli.spec.ast import Mission
from itmp_cli.world import World


def _world(obstacle: dict) -> World:
    return World.model_validate(
        {
            "workspace": {"x": [0, 10000], "y": [0, 6000]},
            "robot": {"start": [1000, 3000], "size": 600},
            "obstacles": [obstacle, {"name": "box", "x": [8000, 8600], "y": [2500, 6000]}],
            "locations": {"goal": [9500, 3000]},
        }
    )


DIAMOND = _world({"name": "diamond", "polygon": [[5000, 1000], [7000, 3000], [5000, 5000], [3000, 3000]]})
MISSION = "F GoTo(goal) & F GoHome"


def _plan(world: World, text: str = MISSION, **request):
    planner = Planner(Mission(parse_formula(text)), world, Request(**request))
    return planner.plan(), planner


@pytest.mark.parametrize("solver", ["highs", "cbc", "z3"])
def test_the_back_ends_agree_round_a_diamond(solver: str) -> None:
    """GoHome holds at once (the start is home); then round the diamond's south corner (inflated: y = 700)
    and under the box: down 2300, east 8500, up 2300 = 13100."""
    plan, _ = _plan(DIAMOND, solver=solver, horizon=4)
    assert plan.objective_value == pytest.approx(13100)
    assert plan.verified


def test_cpsat_declines_a_slanted_edge_and_auto_takes_z3() -> None:
    # README, "Which solver": Z3 for the models CP-SAT declines whose coefficients are short decimals
    with pytest.raises(SolverError, match="slanted polygon edge"):
        _plan(DIAMOND, solver="cpsat", horizon=4)
    plan, _ = _plan(DIAMOND, horizon=4)
    assert plan.solver == "z3" and plan.verified


def test_an_axis_aligned_polygon_plans_as_the_same_rectangle_with_cpsat() -> None:
    square = _world({"name": "block", "polygon": [[3000, 1000], [7000, 1000], [7000, 5000], [3000, 5000]]})
    rectangle = _world({"name": "block", "x": [3000, 7000], "y": [1000, 5000]})
    as_polygon, _ = _plan(square, solver="cpsat")
    as_rectangle, _ = _plan(rectangle, solver="cpsat")
    assert as_polygon.objective_value == pytest.approx(as_rectangle.objective_value)
    assert as_polygon.solver == "cpsat"


def test_the_claimed_bound_is_never_above_a_plan_at_a_larger_horizon() -> None:
    plan, planner = _plan(DIAMOND)
    bound = planner.prior.bound
    assert bound is not None and bound <= plan.objective_value + 1e-6
    for horizon in range(plan.horizon + 1, plan.horizon + 4):
        larger, _ = _plan(DIAMOND, horizon=horizon, solver="highs")
        assert bound <= larger.objective_value + 1e-6
        if plan.optimality == "global":
            assert plan.objective_value <= larger.objective_value + 1e-6


def test_the_example_plans_and_verifies(tmp_path) -> None:
    spec, world = ROOT / "specs" / "polygons" / "mission.ltl", ROOT / "specs" / "polygons" / "world.yaml"
    out = tmp_path / "plan.json"
    planned = run_itmp("plan", spec, world, "--format", "json", "-o", out)
    assert planned.returncode == 0, planned.stderr
    checked = run_itmp("verify", spec, world, out)
    assert checked.returncode == 0, checked.stderr
    assert json.loads(out.read_text())["objective"]["value"] == pytest.approx(17800)


def test_verify_rejects_a_step_through_the_diamond(tmp_path) -> None:
    spec, world = ROOT / "specs" / "polygons" / "mission.ltl", ROOT / "specs" / "polygons" / "world.yaml"
    out = tmp_path / "plan.json"
    assert run_itmp("plan", spec, world, "--format", "json", "-o", out).returncode == 0
    plan = json.loads(out.read_text())
    plan["waypoints"][1].update(x=1000.0, y=2000.0)  # the first step then goes ...
    plan["waypoints"][2].update(x=4000.0, y=2000.0)  # ... straight through the diamond's middle
    out.write_text(json.dumps(plan))
    checked = run_itmp("verify", spec, world, out)
    assert checked.returncode == 4
    assert "runs into obstacle 'diamond'" in checked.stdout + checked.stderr
