"""Tasks and jobs in any order: the dynamic programme against brute force over every order, the planner proving such
missions optimal without a solver, and the relaxed bound (movable objects) against the MILP."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, reject, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from itmp_cli.errors import NoPlanError, SolverError
from itmp_cli.oracle.geometry import chain_cost, distance_table
from itmp_cli.oracle.tours import all_held, best_tour, ordered_chain, unordered_visits
from itmp_cli.plan import Objective, manhattan_length
from itmp_cli.planning.planner import Planner
from itmp_cli.planning.prior import compute_prior
from itmp_cli.planning.request import Request
from itmp_cli.spec import ast, parse_formula
from itmp_cli.world import World

sys.path.insert(0, str(Path(__file__).parent))

from warehouse import any_order, warehouse  # noqa: E402


def _world(objects, obstacles, targets, movable=(), goals=()) -> World:
    """The world, or the example rejected when the drawing put the start inside an obstacle."""
    try:
        return _build(objects, obstacles, targets, movable, goals)
    except ValidationError:
        reject()


def _build(objects, obstacles, targets, movable=(), goals=()) -> World:
    return World.model_validate(
        {
            "workspace": {"x": [0, 10000], "y": [0, 10000]},
            "robot": {"start": [500, 500], "size": 400, "home": [500, 9500]},
            "objects": [{"id": i + 1, "position": list(p), "movable": i + 1 in movable} for i, p in enumerate(objects)],
            "obstacles": [{"name": f"o{i}", "x": [x, x + w], "y": [y, y + h]} for i, (x, y, w, h) in enumerate(obstacles)],
            "locations": {
                **{f"t{i + 1}": list(p) for i, p in enumerate(targets)},
                **{f"g{i + 1}": list(p) for i, p in enumerate(goals)},
            },
        }
    )


def _brute_force(visits, world, one_object: bool) -> float | None:
    """The cheapest order by trying every order that keeps the precedences and the rule's hands: a held object
    (every dropped one with ``one_object``) goes from its pick-up to its drop-off with only go-tos between.
    Each order's cost is the least over the poses, over geometry.distance_table's A* legs."""
    obstacles = [r for _, r in world.inflated_obstacles()]
    start = tuple(map(float, world.robot.start))
    poses = [[p for _, p in v.poses] for v in visits]
    table = distance_table([start, *(p for ps in poses for p in ps)], world.workspace, obstacles)
    drop_of = {v.task.obj: i for i, v in enumerate(visits) if isinstance(v.task, ast.DropOff)}
    best = math.inf

    def extend(done: frozenset[int], hand: int | None, reached: dict) -> None:
        nonlocal best
        if not reached:
            return
        if len(done) == len(visits):
            best = min(best, min(reached.values()))
            return
        for i, v in enumerate(visits):
            travels = isinstance(v.task, (ast.GoTo, ast.GoHome))
            if i in done or not set(v.after) <= done or (hand is not None and i != hand and not travels):
                continue
            if i == hand:
                after = None
            elif travels:
                after = hand
            else:
                after = drop_of.get(v.carries) if v.carries is not None and (v.held or one_object) else None
            nxt = {}
            for q in poses[i]:
                costs = [c + table[p][q] for p, c in reached.items() if p in table and q in table[p]]
                if costs:
                    nxt[q] = min(costs)
            extend(done | {i}, after, nxt)

    extend(frozenset(), None, {start: 0.0} if start in table else {})
    return None if best == math.inf else best


cells = st.integers(1, 18).map(lambda c: c * 500)
points = st.tuples(cells, cells)


def _deliveries(max_obstacles: int, objects: tuple[int, int] = (1, 2), max_goals: int = 0) -> dict[str, st.SearchStrategy]:
    """Objects (between the two counts), a target per object slot, go-to points and a few rectangles."""
    max_objects = objects[1]
    return {
        "objects": st.lists(points, min_size=objects[0], max_size=max_objects, unique=True),
        "targets": st.lists(points, min_size=max_objects, max_size=max_objects, unique=True),
        "goals": st.lists(points, max_size=max_goals, unique=True),
        "obstacles": st.lists(
            st.tuples(cells, cells, st.sampled_from([500, 1000]), st.sampled_from([500, 2000])), max_size=max_obstacles
        ),
    }


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(**_deliveries(max_obstacles=3, objects=(2, 4), max_goals=2), data=st.data())
def test_the_dynamic_programme_equals_brute_force_over_every_order(objects, targets, goals, obstacles, data) -> None:
    # 2 to 4 objects, some movable; each job written as a pick-up then a drop-off, or as its drop-off alone;
    # some go-to visits; home at any time, or after every job
    n = len(objects)
    goals = goals[: 4 - n]  # at most 8 visits besides home, for the brute force
    movable = data.draw(st.sets(st.integers(1, n), max_size=2), label="movable")
    home_last = data.draw(st.booleans(), label="home last")
    world = _world(objects, obstacles, targets, movable, goals)
    forms = (
        [
            "F (PickUp[{j}] & F (DropOff[{j}, t{j}] & F GoHome))",
            "F (DropOff[{j}, t{j}] & F GoHome)",
            "PickUp[{j}] U DropOff[{j}, t{j}] U GoHome",
        ]
        if home_last
        else ["F (PickUp[{j}] & F DropOff[{j}, t{j}])", "F DropOff[{j}, t{j}]", "PickUp[{j}] U DropOff[{j}, t{j}]"]
    )
    jobs = [data.draw(st.sampled_from(forms), label=f"job {j}").format(j=j) for j in range(1, n + 1)]
    tasks = [*jobs, *(f"F GoTo(g{k + 1})" for k in range(len(goals))), *([] if home_last else ["F GoHome"])]
    visits = unordered_visits(parse_formula(" & ".join(tasks)), world)
    assert visits is not None and len(visits) == 2 * n + len(goals) + 1
    assert all(v.held == (v.carries not in movable) for v in visits if v.carries is not None)
    event(f"{n} objects, {len(movable)} movable, {len(goals)} go-tos")
    tours = {}
    for one_object in (False, True):
        tour = tours[one_object] = best_tour(visits, world, one_object)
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
    if not movable:
        assert all_held(visits) and tours[False] == tours[True]  # one order for the bound and the first plan


def test_only_conjunctions_of_tasks_and_jobs_with_known_poses() -> None:
    world = _world([(3000, 3000), (5000, 5000)], [], [(6000, 6000), (8000, 2000)])
    assert unordered_visits(parse_formula("F GoTo(t1)"), world) is None  # one task: nothing to order
    assert unordered_visits(parse_formula("F DropOff[1] & F GoHome"), world) is None  # where is not known
    assert unordered_visits(parse_formula("F DropOff[1, t1] & F DropOff[1, t2]"), world) is None  # dropped twice
    visits = unordered_visits(parse_formula("F GoTo(t1) & G x >= 0 & F PickUp[1] & F GoTo(t1)"), world)
    assert [v.task for v in visits] == [ast.GoTo("t1"), ast.PickUp(1)]
    assert not visits[1].held  # nothing drops it: the hands are free after the pick-up
    chain = ordered_chain(visits, best_tour(visits, world, one_object=True))
    assert isinstance(chain, ast.Until)
    # jobs, one sent home after it, and F GoHome: one visit home, after that job's drop-off
    visits = unordered_visits(
        parse_formula("F (PickUp[1] & F (DropOff[1, t1] & F GoHome)) & PickUp[2] U DropOff[2, t2] & F GoHome"), world
    )
    assert [v.task for v in visits] == [ast.PickUp(1), ast.DropOff(1, "t1"), ast.GoHome(), ast.PickUp(2), ast.DropOff(2, "t2")]
    assert [v.after for v in visits] == [(), (0,), (1,), (), (3,)]
    assert [v.held for v in visits] == [True, False, False, True, False]
    # a second PickUp[2] atom lets object 2 be picked up twice: its job keeps only its order
    visits = unordered_visits(
        parse_formula("F (PickUp[1] & F DropOff[1, t1]) & F (PickUp[2] & F DropOff[2, t2]) & G (PickUp[2] -> x > 0)"), world
    )
    assert [v.held for v in visits if v.carries is not None] == [True, False]
    assert not all_held(visits)
    # forms the dynamic programme does not take are left to the rest of the planner
    assert unordered_visits(parse_formula("F (PickUp[1] & X F DropOff[1, t1]) & F (PickUp[2] & F DropOff[1, t2])"), world) is None


def _pickdrop_3(movable=()) -> World:
    """The pickdrop-3 world of the benchmarks."""
    return _world(
        [(3100, 1000), (4000, 7900), (1000, 5000)],
        [(3000, 2000, 1000, 4000), (6000, 4000, 1000, 4000)],
        [(8900, 8500), (1700, 7100), (9400, 9100)],
        movable,
    )


def test_three_deliveries_in_any_order_are_proven_optimal_without_a_solver() -> None:
    # issue 12's example on the pickdrop-3 world: with the order left free, Z3 ran over 300 s and HiGHS found
    # no plan in 120 s; then the tour gave CP-SAT a start. Under the rule that objects move only when the
    # mission asks, the one-object tour is the bound: the first plan meets it.
    world = _pickdrop_3()
    mission = ast.Mission(parse_formula("F DropOff[1, t1] & F DropOff[2, t2] & F DropOff[3, t3] & F GoHome"))
    planner = Planner(mission, world, Request(time_limit=60))
    plan = planner.plan()
    assert plan.verified and plan.status == "optimal" and plan.optimality == "global" and not plan.solver_used
    visits = unordered_visits(mission.formula, world)
    one_object = best_tour(visits, world, one_object=True)
    assert plan.objective_value == pytest.approx(one_object.cost) == pytest.approx(plan.bound)


def test_a_movable_object_keeps_the_weaker_bound() -> None:
    # a movable object may be set down on the way and fetched later: its job keeps only its order, and the
    # bound lets the robot hold it while it takes the next one (the relaxation the checker cannot refuse)
    world = _world([(1000, 500), (1500, 500)], [], [(9000, 9000), (9000, 8000)], movable={1})
    mission = ast.Mission(parse_formula("F (PickUp[1] & F DropOff[1, t1]) & F (PickUp[2] & F DropOff[2, t2])"))
    visits = unordered_visits(mission.formula, world)
    relaxed, one_object = best_tour(visits, world, one_object=False), best_tour(visits, world, one_object=True)
    assert relaxed.cost < one_object.cost  # both picked up, then both dropped: one trip instead of two
    prior = compute_prior(mission, world, (Objective.MANHATTAN,), "tight")
    assert prior.bound == pytest.approx(relaxed.cost)
    assert manhattan_length(prior.first) == pytest.approx(one_object.cost)  # the first plan: one at a time
    held = _world([(1000, 500), (1500, 500)], [], [(9000, 9000), (9000, 8000)])
    assert compute_prior(mission, held, (Objective.MANHATTAN,), "tight").bound == pytest.approx(one_object.cost)


def test_eight_jobs_in_any_order_are_proven_optimal_without_a_solver() -> None:
    world = World.model_validate(warehouse(8))
    mission = ast.Mission(parse_formula(any_order(8, home_last=True)))
    plan = Planner(mission, world, Request(time_limit=60)).plan()
    assert plan.verified and plan.optimality == "global" and not plan.solver_used
    assert plan.objective_value == pytest.approx(plan.bound)
    assert plan.tasks[-1][1] == "GoHome"  # after every drop-off


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(**_deliveries(max_obstacles=2))
def test_the_tour_bound_never_exceeds_the_milp_optimum(objects, targets, goals, obstacles) -> None:
    # movable objects: the bound that lets them be set down on the way, which the MILP allows for every object
    world = _world(objects, obstacles, targets, movable=set(range(1, len(objects) + 1)))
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
