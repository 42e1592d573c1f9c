"""The first plan has the fewest steps among the shortest plans, and settles every horizon from there.

F, the first plan's number of steps, is a true minimum: at horizon F the MILP's optimum is the exact
geometric length, and at F - 1 it has no plan or only longer ones. At every K >= F the first plan,
padded with Stay steps, is the answer without a solver (docs/encoding.md, "Fewest steps among the
shortest paths").
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from itmp_cli.errors import NoPlanError
from itmp_cli.oracle.geometry import manhattan_shortest_path
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import ast, parse_formula
from itmp_cli.world import World

SIZE = 100
CLEARANCE = 1


def fast(examples: int) -> settings:
    return settings(max_examples=examples, derandomize=True, deadline=None, suppress_health_check=list(HealthCheck))


@st.composite
def worlds(draw, max_obstacles: int = 6, with_object: bool = False) -> World:
    """A few rectangles in the middle of the room, the start near one corner and the goal near the other,
    so that most shortest paths need several steps."""
    rects = []
    for _ in range(draw(st.integers(1, max_obstacles))):
        x0, y0 = draw(st.integers(10, SIZE - 30)), draw(st.integers(10, SIZE - 30))
        w, h = draw(st.integers(2, 50)), draw(st.integers(2, 50))
        rects.append({"name": f"o{len(rects)}", "x": [x0, min(x0 + w, SIZE)], "y": [y0, min(y0 + h, SIZE)]})
    near, far = st.integers(0, 25), st.integers(SIZE - 25, SIZE)
    point = st.tuples(st.integers(0, SIZE), st.integers(0, SIZE))
    data = {
        "workspace": {"x": [0, SIZE], "y": [0, SIZE]},
        "robot": {"start": list(draw(st.tuples(near, near))), "size": 2 * CLEARANCE},
        "obstacles": rects,
        "locations": {"goal": list(draw(st.one_of(st.tuples(far, far), st.tuples(near, far), st.tuples(far, near))))},
    }
    if with_object:
        data["objects"] = [{"id": 1, "position": list(draw(point))}]
    try:
        return World.model_validate(data)
    except ValueError:  # a start, goal or object inside an obstacle
        assume(False)
        raise


def _mission(spec: str) -> ast.Mission:
    return ast.Mission(parse_formula(spec), "random.ltl")


def _first(spec: str, world: World) -> tuple[int, float] | None:
    """The first plan's number of steps and the exact lower bound, None when there is no first plan."""
    try:
        prior = Planner(_mission(spec), world, Request()).prior
    except NoPlanError:  # the chain cannot be reached
        return None
    return None if prior.first is None or prior.bound is None else (len(prior.first) - 1, prior.bound)


def _solved(spec: str, world: World, horizon: int) -> float | None:
    """The MILP's optimum at one horizon (the solver is made to run), None when it has no plan."""
    try:
        plan = Planner(_mission(spec), world, Request(horizon=horizon, solver="highs", always_solve=True)).plan()
    except NoPlanError:
        return None
    assert plan.verified and plan.solver_used and plan.status == "optimal"
    return plan.objective_value


def _assert_a_true_minimum(spec: str, world: World, first: tuple[int, float]) -> None:
    steps, length = first
    assert _solved(spec, world, steps) == pytest.approx(length, rel=1e-6)
    if steps > 1:
        fewer = _solved(spec, world, steps - 1)
        assert fewer is None or fewer > length * (1 + 1e-6), f"{steps - 1} steps reach {fewer}, as short as {length}"


def _assert_settled_from_there_on(spec: str, world: World, first: tuple[int, float]) -> None:
    steps, length = first
    for horizon in (steps, steps + 1, steps + 4):
        plan = Planner(_mission(spec), world, Request(horizon=horizon)).plan()
        assert plan.verified and not plan.solver_used and plan.optimality == "global"
        assert plan.objective_value == pytest.approx(length, rel=1e-6) and len(plan.waypoints) == horizon + 1


# --------------------------------------------------------------------------- a world where fewest bends lose


FEWER_THAN_BENDS = World.model_validate(
    {
        # inflated by 1: [100, 160]x[0, 30], [50, 100]x[110, 160], [120, 160]x[0, 50], [10, 50]x[50, 60]
        "workspace": {"x": [0, 200], "y": [0, 200]},
        "robot": {"start": [40, 0], "size": 2},
        "obstacles": [
            {"name": "a", "x": [101, 159], "y": [1, 29]},
            {"name": "b", "x": [51, 99], "y": [111, 159]},
            {"name": "c", "x": [121, 159], "y": [1, 49]},
            {"name": "d", "x": [11, 49], "y": [51, 59]},
        ],
        "locations": {"goal": [110, 70]},
    }
)


def test_two_steps_where_the_fewest_bends_cut_greedily_took_three() -> None:
    obstacles = [r for _, r in FEWER_THAN_BENDS.inflated_obstacles()]
    bends = manhattan_shortest_path((40, 0), (110, 70), FEWER_THAN_BENDS.workspace, obstacles)
    assert bends is not None and len(bends.points) == 4  # (40,0) (100,0) (100,70) (110,70): no two of them merge
    first = _first("F GoTo(goal)", FEWER_THAN_BENDS)
    assert first == (2, 140.0)
    _assert_a_true_minimum("F GoTo(goal)", FEWER_THAN_BENDS, first)
    _assert_settled_from_there_on("F GoTo(goal)", FEWER_THAN_BENDS, first)


# --------------------------------------------------------------------------- random worlds


@fast(12)
@given(worlds())
def test_the_first_plan_is_the_fewest_steps_of_a_shortest_goto(world: World) -> None:
    first = _first("F GoTo(goal)", world)
    assume(first is not None)
    _assert_a_true_minimum("F GoTo(goal)", world, first)


@fast(15)
@given(worlds())
def test_every_horizon_from_the_fewest_steps_on_is_settled_without_a_solver(world: World) -> None:
    first = _first("F GoTo(goal)", world)
    assume(first is not None)
    _assert_settled_from_there_on("F GoTo(goal)", world, first)


@fast(4)
@given(worlds(max_obstacles=3, with_object=True))
def test_pick_and_drop_fewest_steps(world: World) -> None:
    spec = "PickUp[1] U DropOff[1, goal]"
    first = _first(spec, world)
    assume(first is not None)
    _assert_a_true_minimum(spec, world, first)
    _assert_settled_from_there_on(spec, world, first)
