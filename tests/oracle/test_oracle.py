"""Property tests: on random worlds the planner's Manhattan optimum equals the exact geometric oracle's.

With a horizon at least the number of segments of an oracle path, the oracle path is a feasible plan
(each of its axis-parallel segments satisfies the side rule), and no plan can be shorter than the exact
rectilinear shortest path, so the two optima must agree.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from itmp_cli.oracle.bounds import manhattan_lower_bound
from itmp_cli.oracle.geometry import manhattan_shortest_path
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import ast, parse_formula
from itmp_cli.world import World

SIZE = 100
CLEARANCE = 1


@st.composite
def worlds(draw, max_obstacles: int = 12, with_object: bool = False) -> World:
    rects = []
    for _ in range(draw(st.integers(0, max_obstacles))):
        x0, y0 = draw(st.integers(0, SIZE - 10)), draw(st.integers(0, SIZE - 10))
        w, h = draw(st.integers(2, 30)), draw(st.integers(2, 30))
        rects.append({"name": f"o{len(rects)}", "x": [x0, min(x0 + w, SIZE)], "y": [y0, min(y0 + h, SIZE)]})
    point = st.tuples(st.integers(0, SIZE), st.integers(0, SIZE))
    start = draw(point)
    inflated = [(r["x"][0] - CLEARANCE, r["x"][1] + CLEARANCE, r["y"][0] - CLEARANCE, r["y"][1] + CLEARANCE) for r in rects]
    assume(not any(a < start[0] < b and c < start[1] < d for a, b, c, d in inflated))
    data = {
        "workspace": {"x": [0, SIZE], "y": [0, SIZE]},
        "robot": {"start": list(start), "size": 2 * CLEARANCE},
        "obstacles": rects,
        "locations": {"goal": list(draw(point))},
    }
    if with_object:
        data["objects"] = [{"id": 1, "position": list(draw(point))}]
    return World.model_validate(data)


def _segments(world: World, a, b) -> int | None:
    path = manhattan_shortest_path(a, b, world.workspace, [r for _, r in world.inflated_obstacles()])
    return None if path is None else max(len(path.points) - 1, 1)


def _optimum(world: World, spec: str, horizon: int, solver: str) -> dict:
    mission = ast.Mission(parse_formula(spec), "random.ltl")
    plan = Planner(mission, world, Request(horizon=horizon, solver=solver, always_solve=True)).plan()
    assert plan.verified and plan.solver_used
    return plan.to_json(timing=False)


@pytest.mark.parametrize("solver, examples", [("highs", 40), ("cpsat", 40), ("cbc", 10)])
def test_goto_optimum_equals_the_oracle(solver: str, examples: int) -> None:
    @settings(max_examples=examples, derandomize=True, deadline=None, suppress_health_check=list(HealthCheck))
    @given(worlds())
    def check(world: World) -> None:
        goal = world.locations["goal"]
        segments = _segments(world, world.robot.start, goal)
        assume(segments is not None)
        mission = ast.Mission(parse_formula("F GoTo(goal)"))
        oracle = manhattan_lower_bound(mission, world)
        plan = _optimum(world, "F GoTo(goal)", segments, solver)
        assert plan["status"] == "optimal" and plan["optimality"] == "global"
        assert plan["objective"]["value"] == pytest.approx(oracle, rel=1e-6, abs=1e-6)

    check()


@settings(max_examples=20, derandomize=True, deadline=None, suppress_health_check=list(HealthCheck))
@given(worlds(max_obstacles=6, with_object=True))
def test_pickup_then_goto_optimum_equals_the_oracle(world: World) -> None:
    goal = world.locations["goal"]
    poses = [pose for _, pose in world.poses_in_front(1, world.object(1).position)]
    legs = [(_segments(world, world.robot.start, p), _segments(world, p, goal)) for p in poses]
    reachable = [a + b for a, b in legs if a is not None and b is not None]
    assume(reachable)
    spec = "PickUp[1] U GoTo(goal)"
    oracle = manhattan_lower_bound(ast.Mission(parse_formula(spec)), world)
    plan = _optimum(world, spec, max(reachable) + 1, "highs")
    assert plan["status"] == "optimal"
    assert plan["objective"]["value"] == pytest.approx(oracle, rel=1e-6, abs=1e-6)
