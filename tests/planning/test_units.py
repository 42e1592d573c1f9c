"""A plan that meets the bound within the output's rounding is global, in any unit: a world in metres is
proven as the same world in millimetres is (issue 25, item 4)."""

from __future__ import annotations

import pytest

from itmp_cli.oracle.bounds import chain_stages, stages_cost
from itmp_cli.planning.attempt import meets
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import ast, parse_formula
from itmp_cli.world import World


def test_a_value_meets_a_bound_up_to_one_unit_of_the_last_printed_decimal() -> None:
    assert meets(62.5, 62.499) and meets(62.50000000000001, 62.499) and meets(62.5, 62.5)
    assert not meets(62.5, 62.4985)  # more than the output's rounding apart
    assert meets(62500.0, 62500.0) and meets(62500.06, 62500.0)  # the relative slack of sums
    assert not meets(62500.0, 62499.0)  # a millimetre is no rounding in a world of millimetres


def block_world(scale: float) -> World:
    """A block between the start and the goal, a detour as long above it as below: the shortest path
    the geometry takes first runs below, where the mission forbids."""
    return World.model_validate(
        {
            "workspace": {"x": [0, 10000 * scale], "y": [0, 10000 * scale]},
            "robot": {"start": [500 * scale, 5000 * scale], "heading": 0, "size": 400 * scale},
            "obstacles": [{"name": "block", "x": [4000 * scale, 6000 * scale], "y": [3000 * scale, 7000 * scale]}],
            "locations": {"goal": [7000 * scale, 5000 * scale]},
        }
    )


@pytest.mark.parametrize("scale", [1, 0.001])
def test_a_metre_world_is_proven_as_its_millimetre_twin(scale: float) -> None:
    mission = ast.Mission(parse_formula(f"F GoTo(goal) & G (y >= {4000 * scale:g})"))
    world = block_world(scale)
    if scale != 1:  # the case at hand: in metres the sum falls below 10.9, and the bound, rounded down, to 10.899
        assert stages_cost(chain_stages(mission.formula, world), world) == 10.899
    plan = Planner(mission, world, Request(objective="manhattan", time_limit=60)).plan()
    assert plan.objective_value == pytest.approx(10900 * scale)
    assert (plan.optimality, plan.horizon, plan.solver_used) == ("global", 3, True)
