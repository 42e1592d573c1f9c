"""`T U[a,b] ψ` counts its window from the first time T is done (docs/semantics.md, "The task chain"):
picking the object up again later, and dropping it in place, cannot meet "dropped within two steps"."""

from __future__ import annotations

import copy

import pytest
from conftest import SEED_SPEC, SEED_WORLD

from itmp_cli.check.verify import truth_values
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import load_formula, parse_formula
from itmp_cli.spec.ast import Mission
from itmp_cli.world import load_world

WORLD = load_world(SEED_WORLD)


def gamed_trace() -> dict:
    """The seed plan up to the drop at the dock (picked at 2, dropped at 5), then picked up and
    dropped again in place at 6 and 7: the trace the issue saw for `U[1,2]`."""
    plan = Planner(load_formula(SEED_SPEC), WORLD, Request()).plan().to_json(timing=False)
    points = plan["waypoints"][:6]
    dropped = points[5]
    pick = {**copy.deepcopy(dropped), "k": 6, "primitive": "PickUp", "object": 1, "carrying": 1, "target": None}
    drop = {**copy.deepcopy(dropped), "k": 7, "primitive": "DropOff", "object": 1, "carrying": None, "target": None}
    return {"horizon": 7, "objective": {"kind": "feasible", "value": 0.0}, "waypoints": [*points, pick, drop]}


def test_the_window_counts_from_the_first_pick_up() -> None:
    trace = gamed_trace()
    assert truth_values(parse_formula("PickUp[1] U[1,2] DropOff[1]"), WORLD, trace)[0] is False
    assert truth_values(parse_formula("PickUp[1] U[1,3] DropOff[1]"), WORLD, trace)[0] is True
    # The weaker reading is still there for whoever means it.
    assert truth_values(parse_formula("F (PickUp[1] & F[1,2] DropOff[1])"), WORLD, trace)[0] is True


@pytest.mark.parametrize("solver", ["cpsat", "highs"])
def test_the_planner_meets_the_window_from_the_first_pick_up(solver: str) -> None:
    """Dropped at the dock within three steps of the first pick-up: carry it there in two GoTo steps."""
    text = "PickUp[1] U[1,3] DropOff[1, dock]"
    world = WORLD.model_copy(update={"locations": {"dock": (-4000.0, 4000.0)}})
    result = Planner(Mission(parse_formula(text)), world, Request(solver=solver)).plan()
    kinds = [w.primitive for w in result.waypoints]
    first_pick = kinds.index("PickUp")
    drops = [i for i, kind in enumerate(kinds) if kind == "DropOff"]
    assert kinds.count("PickUp") == 1 and drops and 1 <= drops[0] - first_pick <= 3
