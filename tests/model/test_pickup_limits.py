"""Objects move only when the mission asks (docs/semantics.md): the model picks an object up at most as
often as the mission's PickUp and DropOff atoms say, an object it does not name never, unless the world
marks the object ``movable``. Each plan here is the MILP's (``always_solve``), not the exact geometry's."""

from __future__ import annotations

import copy

import pytest

from itmp_cli.backends import Status, get_backend
from itmp_cli.model.core import LinExpr, ge
from itmp_cli.model.dynamics import step_kind
from itmp_cli.model.encoder import Encoding
from itmp_cli.plan import Primitive
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import parse_formula
from itmp_cli.spec.ast import Mission
from itmp_cli.world import World

# Robot side 200 (held 100 ahead). Object 2 lies on the straight way from the start to object 1 and d1.
# The chain's own order: 4900 to object 1, 4000 to d1, 8000 back to object 2, 7000 to d2: 23900.
# Carrying object 2 ahead to d2 first, then fetching it again there: 900 + 7000 + 3000 + 4000 + 1000 = 15900.
LINE = {
    "workspace": {"x": [-1000, 10000], "y": [-1000, 1000]},
    "robot": {"start": [0, 0], "size": 200},
    "objects": [
        {"id": 1, "position": [5000, 0], "approach": [0]},
        {"id": 2, "position": [1000, 0], "approach": [0]},
    ],
    "locations": {"d1": [9000, 0], "d2": [8000, 0]},
}
CHAIN = "PickUp[1] U DropOff[1, d1] U PickUp[2] U DropOff[2, d2]"
TWICE = CHAIN + " & F (PickUp[2] & F DropOff[2, d2])"
"""Object 2 named by two PickUp and two DropOff atoms: it may be picked up twice."""
ROOM = 12
"""A horizon with room for the early move: carrying object 2 ahead, and a third pick-up of it besides."""


def line(movable: bool = False) -> World:
    data = copy.deepcopy(LINE)
    data["objects"][1]["movable"] = movable
    return World.model_validate(data)


def plan(text: str, world: World, solver: str = "cpsat"):
    return Planner(Mission(parse_formula(text)), world, Request(solver=solver, always_solve=True, horizon=ROOM)).plan()


def pickups(result, obj: int) -> list[int]:
    return [w.k for w in result.waypoints if w.primitive == Primitive.PICKUP and w.object == obj]


@pytest.mark.parametrize("solver", ["cpsat", "highs"])
def test_a_chain_moves_an_object_only_at_its_own_pickup(solver: str) -> None:
    result = plan(CHAIN, line(), solver)
    assert result.objective_value == pytest.approx(23900)
    drop = next(w.k for w in result.waypoints if w.primitive == Primitive.DROPOFF and w.object == 1)
    assert len(pickups(result, 2)) == 1 and pickups(result, 2)[0] > drop
    # the world does tempt: with object 2 movable, carrying it ahead first is shorter
    moved = plan(CHAIN, line(movable=True), solver)
    assert moved.objective_value == pytest.approx(15900)
    assert len(pickups(moved, 2)) == 2


def test_an_unnamed_object_has_no_pickup_binaries() -> None:
    """The mission names object 1 only: object 2 is modelled (a list of objects may hold it) but never picked up."""
    encoding = Encoding(parse_formula("PickUp[1] U DropOff[1, d1]"), line(), 3, [1, 2])
    steps = encoding.fleet.robots[0].step[1]
    assert step_kind(Primitive.PICKUP, 1) in steps
    assert step_kind(Primitive.PICKUP, 2) not in steps and step_kind(Primitive.DROPOFF, 2) not in steps
    movable = Encoding(parse_formula("PickUp[1] U DropOff[1, d1]"), line(movable=True), 3, [1, 2])
    assert step_kind(Primitive.PICKUP, 2) in movable.fleet.robots[0].step[1]


def at_least_pickups(text: str, world: World, obj: int, count: int) -> Status:
    """Whether the model of the mission at horizon ROOM has a plan that picks ``obj`` up ``count`` times or more."""
    encoding = Encoding(parse_formula(text), world, ROOM, [1, 2])
    picks = [(st.step[s][step_kind(Primitive.PICKUP, obj)], 1.0) for st in encoding.fleet.robots for s in range(1, ROOM + 1)]
    encoding.model.add(ge(LinExpr.build(picks), count))
    return get_backend("cpsat").solve(encoding.model, time_limit=None, optimise=False).status


def test_a_limit_of_two_allows_two_pickups_and_no_third() -> None:
    result = plan(TWICE, line())
    assert result.objective_value == pytest.approx(15900)  # the early move is now one of the two asked for
    assert len(pickups(result, 2)) == 2
    assert at_least_pickups(TWICE, line(), 2, 2).has_plan
    assert at_least_pickups(TWICE, line(), 2, 3) is Status.INFEASIBLE
    assert at_least_pickups(TWICE, line(movable=True), 2, 3).has_plan
