"""Unordered tasks: the Held–Karp order against brute force over every order, and the bound against the MILP."""

from __future__ import annotations

import itertools

import pytest
from hypothesis import HealthCheck, event, given, reject, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from itmp_cli.errors import NoPlanError, SolverError
from itmp_cli.oracle.geometry import chain_cost
from itmp_cli.oracle.tours import best_tour, ordered_chain, unordered_visits
from itmp_cli.planning.planner import Planner
from itmp_cli.planning.request import Request
from itmp_cli.spec import ast, parse_formula
from itmp_cli.world import World


def _world(objects: list[tuple[int, int]], obstacles: list[tuple[int, int, int, int]], targets: list[tuple[int, int]]) -> World:
    """The world, or the example rejected when the drawing put the start inside an obstacle."""
    try:
        return _build(objects, obstacles, targets)
    except ValidationError:
        reject()


def _build(objects, obstacles, targets) -> World:
    return World.model_validate(
        {
            "workspace": {"x": [0, 10000], "y": [0, 10000]},
            "robot": {"start": [500, 500], "size": 400, "home": [500, 9500]},
            "objects": [{"id": i + 1, "position": list(p)} for i, p in enumerate(objects)],
            "obstacles": [{"name": f"o{i}", "x": [x, x + w], "y": [y, y + h]} for i, (x, y, w, h) in enumerate(obstacles)],
            "locations": {f"t{i + 1}": list(p) for i, p in enumerate(targets)},
        }
    )


def _brute_force(visits, world, one_object: bool) -> float | None:
    """The cheapest order by trying every permutation that keeps the precedences (and one object at a time)."""
    obstacles = [r for _, r in world.inflated_obstacles()]
    best = None
    for order in itertools.permutations(range(len(visits))):
        place = {v: k for k, v in enumerate(order)}
        if any(v.after is not None and place[v.after] > place[i] for i, v in enumerate(visits)):
            continue
        if one_object and not _one_at_a_time(visits, order):
            continue
        cost = chain_cost(world.robot.start, [[p for _, p in visits[i].poses] for i in order], world.workspace, obstacles)
        if cost is not None and (best is None or cost < best):
            best = cost
    return best


def _one_at_a_time(visits, order) -> bool:
    held = None
    for i in order:
        v = visits[i]
        if v.carries is not None:
            if held is not None:
                return False
            held = v.carries
        elif isinstance(v.task, ast.DropOff):
            held = None
    return True


cells = st.integers(1, 18).map(lambda c: c * 500)
points = st.tuples(cells, cells)


def _deliveries(max_obstacles: int) -> dict[str, st.SearchStrategy]:
    """One or two objects, a target per object slot, and a few rectangles."""
    return {
        "objects": st.lists(points, min_size=1, max_size=2, unique=True),
        "targets": st.lists(points, min_size=2, max_size=2, unique=True),
        "obstacles": st.lists(
            st.tuples(cells, cells, st.sampled_from([500, 1000]), st.sampled_from([500, 2000])), max_size=max_obstacles
        ),
    }


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(**_deliveries(max_obstacles=3))
def test_held_karp_equals_brute_force(objects, targets, obstacles) -> None:
    world = _world(objects, obstacles, targets)
    drops = " & ".join(f"F DropOff[{j + 1}, t{j + 1}]" for j in range(len(objects)))
    visits = unordered_visits(parse_formula(f"{drops} & F GoHome"), world)
    assert visits is not None and len(visits) == 2 * len(objects) + 1
    for one_object in (False, True):
        tour = best_tour(visits, world, one_object)
        expected = _brute_force(visits, world, one_object)
        assert (tour is None) == (expected is None)
        if tour is not None:
            assert tour.cost == pytest.approx(expected)
            chained = chain_cost(
                world.robot.start,
                [[p for _, p in visits[i].poses] for i in tour.order],
                world.workspace,
                [r for _, r in world.inflated_obstacles()],
            )
            assert chained == pytest.approx(tour.cost)  # the order it names costs what it says


def test_only_conjunctions_of_eventual_tasks_with_known_poses() -> None:
    world = _world([(3000, 3000)], [], [(6000, 6000), (8000, 2000)])
    assert unordered_visits(parse_formula("F GoTo(t1)"), world) is None  # one task: nothing to order
    assert unordered_visits(parse_formula("F DropOff[1] & F GoHome"), world) is None  # where is not known
    assert unordered_visits(parse_formula("F DropOff[1, t1] & F DropOff[1, t2]"), world) is None  # dropped twice
    visits = unordered_visits(parse_formula("F GoTo(t1) & G x >= 0 & F PickUp[1] & F GoTo(t1)"), world)
    assert [v.task for v in visits] == [ast.GoTo("t1"), ast.PickUp(1)]
    chain = ordered_chain(visits, best_tour(visits, world, one_object=True))
    assert isinstance(chain, ast.Until)


def test_three_unordered_deliveries_start_from_the_best_one_object_tour() -> None:
    # issue 12's example on the pickdrop-3 world: with the order left free, Z3 ran over 300 s and HiGHS
    # found no plan in 120 s; the tour gives the first horizon and a start, CP-SAT the rest.
    world = _world(
        [(3100, 1000), (4000, 7900), (1000, 5000)],
        [(3000, 2000, 1000, 4000), (6000, 4000, 1000, 4000)],
        [(8900, 8500), (1700, 7100), (9400, 9100)],
    )
    mission = ast.Mission(parse_formula("F DropOff[1, t1] & F DropOff[2, t2] & F DropOff[3, t3] & F GoHome"))
    planner = Planner(mission, world, Request(time_limit=60))
    plan = planner.plan()
    assert plan.verified and plan.status == "optimal" and plan.solver == "cpsat"
    visits = unordered_visits(mission.formula, world)
    relaxed, one_object = best_tour(visits, world, one_object=False), best_tour(visits, world, one_object=True)
    first = planner.prior.first
    assert first is not None and len(first) - 1 <= plan.horizon  # the search started at the tour's horizon
    first_length = sum(abs(b.x - a.x) + abs(b.y - a.y) for a, b in zip(first, first[1:]))
    assert first_length == pytest.approx(one_object.cost)  # the first plan follows the one-object tour
    assert relaxed.cost <= plan.objective_value <= one_object.cost + 1e-6
    assert plan.bound == pytest.approx(relaxed.cost)  # the valid bound, not the one-object tour's length


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(**_deliveries(max_obstacles=2))
def test_the_tour_bound_never_exceeds_the_milp_optimum(objects, targets, obstacles) -> None:
    world = _world(objects, obstacles, targets)
    drops = " & ".join(f"F DropOff[{j + 1}, t{j + 1}]" for j in range(len(objects)))
    mission = ast.Mission(parse_formula(f"{drops} & F GoHome"))
    visits = unordered_visits(mission.formula, world)
    relaxed = best_tour(visits, world, one_object=False)
    if relaxed is None:
        return
    # The slides formulation uses no exact geometry, so the bound is not in the model as a cut.
    try:
        plan = Planner(mission, world, Request(solver="cpsat", formulation="slides", max_horizon=14, time_limit=20)).plan()
    except (NoPlanError, SolverError):  # no plan within the horizon: nothing to compare
        event("no plan within the horizon")
        return
    event("compared")
    assert plan.objective_value >= relaxed.cost - 1e-6  # every plan, of any horizon, is at least as long
