"""Bounds and certain failures stay valid with polygons: the task chain's Manhattan cost is exact among
everything (the L1 visibility graph over polygon vertices); the other bounds and the certain failures look
at the rectangles alone, so a place is never called unreachable because of a polygon, only a pose inside one is."""

from __future__ import annotations

import math

import pytest

from itmp_cli.oracle.diagnose import infeasibility_reasons
from itmp_cli.oracle.geometry import euclidean_shortest_path
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import parse_formula
from itmp_cli.spec.ast import Mission
from itmp_cli.world import World

WALL = World.model_validate(
    {
        "workspace": {"x": [0, 100], "y": [0, 100]},
        "robot": {"start": [10, 50], "size": 2},
        "obstacles": [{"name": "wall", "polygon": [[40, 0], [60, 0], [60, 90], [40, 90]]}],
        "locations": {"goal": [90, 50]},
    }
)
"""A wall from the floor to y = 90, inflated by 1: the way goes over (39, 91) and (61, 91)."""
ROUND = 2 * math.hypot(29, 41) + 22


def test_the_visibility_graph_goes_round_polygon_vertices() -> None:
    grown = [p for _, p in WALL.inflated_polygons()]
    path = euclidean_shortest_path((10.0, 50.0), (90.0, 50.0), WALL.workspace, grown)
    assert path is not None and path.points == ((10.0, 50.0), (39.0, 91.0), (61.0, 91.0), (90.0, 50.0))
    assert path.length == pytest.approx(ROUND)


def test_the_bound_is_the_exact_l1_chain_among_polygons_and_holds_at_larger_horizons() -> None:
    """Over the wall and down: 29 + 41 + 22 + 41 + 29 = 162 in L1 (the Euclidean chain is only 122.4, the
    L1 chain among no rectangles 80). The plan meets the bound, so it is global, and no larger horizon
    has a shorter plan."""
    planner = Planner(Mission(parse_formula("F GoTo(goal)")), WALL, Request(solver="cpsat"))
    plan = planner.plan()
    assert planner.prior.bound == pytest.approx(29 + 41 + 22 + 41 + 29)
    assert plan.objective_value == pytest.approx(planner.prior.bound)
    assert plan.optimality == "global"
    for horizon in (plan.horizon + 1, plan.horizon + 2):
        larger = Planner(Mission(parse_formula("F GoTo(goal)")), WALL, Request(solver="cpsat", horizon=horizon)).plan()
        assert larger.objective_value >= planner.prior.bound - 1e-6


SLANTED = World.model_validate(
    {
        "workspace": {"x": [0, 100], "y": [0, 100]},
        "robot": {"start": [10, 20], "size": 2},
        "obstacles": [{"name": "ramp", "polygon": [[30, 0], [70, 0], [50, 80]]}],
        "locations": {"goal": [90, 20]},
    }
)
"""A triangle from the floor to a peak at (50, 80): the way goes round its peak, along slanted edges."""


def test_the_bound_among_slanted_edges_is_below_every_plan_the_solver_finds() -> None:
    planner = Planner(Mission(parse_formula("F GoTo(goal)")), SLANTED, Request(solver="highs"))
    plan = planner.plan()
    bound = planner.prior.bound
    assert bound is not None and bound > 80  # more than the straight line: the triangle is in the way
    for horizon in range(plan.horizon, plan.horizon + 3):
        found = Planner(Mission(parse_formula("F GoTo(goal)")), SLANTED, Request(solver="highs", horizon=horizon)).plan()
        assert found.objective_value >= bound - 1e-6
    assert (plan.optimality == "global") == (plan.objective_value <= bound + 1e-6)


def test_a_pose_inside_a_polygon_is_a_certain_failure() -> None:
    mission = Mission(parse_formula("F GoTo(50, 50)"))
    assert any("inside obstacle 'wall'" in r for r in infeasibility_reasons(mission, WALL))


def test_a_polygon_that_walls_a_place_off_is_not_claimed_as_a_certain_failure() -> None:
    """Relaxations only (the rectangles alone): the diagnosis then says nothing, and the solver decides."""
    closed = World.model_validate(
        {
            **WALL.model_dump(exclude={"fleet", "obstacles"}),
            "obstacles": [{"name": "wall", "polygon": [[40, 0], [60, 0], [60, 100], [40, 100]]}],
        }
    )
    assert infeasibility_reasons(Mission(parse_formula("F GoTo(goal)")), closed) == []
