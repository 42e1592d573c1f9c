"""Euclidean plans from linear pieces: refined until the true length and the proven bound agree within the gap."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from itmp_cli.errors import NoPlanError
from itmp_cli.oracle.geometry import euclidean_shortest_path
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import ast, parse_formula
from itmp_cli.world import World

GAP = 1e-3
ROUNDING = 1e-3
"""Plans print lengths rounded to 3 decimals."""


def world(obstacles: list[tuple[float, float, float, float]], goal=(100, 100)) -> World:
    return World.model_validate(
        {
            "workspace": {"x": [0, 100], "y": [0, 100]},
            "robot": {"start": [0, 0], "size": 2},
            "obstacles": [{"name": f"o{i}", "x": [a, b], "y": [c, d]} for i, (a, b, c, d) in enumerate(obstacles)],
            "locations": {"goal": list(goal)},
        }
    )


def euclidean_plan(w: World, horizon: int | None = None, objective: str = "euclidean") -> dict:
    mission = ast.Mission(parse_formula("F GoTo(goal)"))
    plan = Planner(mission, w, Request(objective=objective, horizon=horizon, solver="highs", gap=GAP)).plan()
    assert plan.verified
    return plan.to_json(timing=False)


def oracle(w: World) -> float:
    path = euclidean_shortest_path(w.robot.start, w.locations["goal"], w.workspace, [r for _, r in w.inflated_obstacles()])
    return path.length


def test_open_room_is_the_straight_line() -> None:
    plan = euclidean_plan(world([]), horizon=1)
    assert plan["status"] == "optimal" and plan["objective"]["gap"] <= GAP
    assert plan["objective"]["value"] == pytest.approx(math.hypot(100, 100), abs=ROUNDING)
    assert plan["objective"]["bound"] <= plan["objective"]["value"]


def test_threading_between_two_walls_matches_the_visibility_graph() -> None:
    w = world([(30, 50, 0, 38), (50, 70, 62, 100)])
    plan = euclidean_plan(w, horizon=3)
    assert oracle(w) == pytest.approx(144.6139014, rel=1e-9)
    assert oracle(w) - ROUNDING <= plan["objective"]["value"] <= oracle(w) * (1 + GAP) + ROUNDING
    assert plan["objective"]["rounds"] >= 2  # the first polygon alone is too coarse


@pytest.mark.parametrize("formulation", ["tight", "eager"])
def test_side_rule_needs_a_breakpoint_where_the_straight_segment_is_free(formulation: str) -> None:
    # The diagonal (0,0)-(100,100) misses the inflated box [59,101]x[-1,41], but its bounding box does not:
    # the side rule, a sufficient condition, needs one breakpoint; lazily or not, the answer is the same.
    w = world([(60, 100, 0, 40)])
    mission = ast.Mission(parse_formula("F GoTo(goal)"))
    one_step = Request(objective="euclidean", horizon=1, solver="highs", formulation=formulation)
    with pytest.raises(NoPlanError):
        Planner(mission, w, one_step).plan()
    assert oracle(w) == pytest.approx(math.hypot(100, 100))
    two_steps = Request(objective="euclidean", horizon=2, solver="highs", formulation=formulation, gap=GAP)
    plan = Planner(mission, w, two_steps).plan().to_json(timing=False)
    assert oracle(w) - ROUNDING <= plan["objective"]["value"] <= oracle(w) * (1 + GAP) + ROUNDING


def test_automatic_horizon_and_a_lexicographic_sequence() -> None:
    w = world([(30, 50, 0, 38), (50, 70, 62, 100)])
    plan = euclidean_plan(w)
    assert plan["horizon"] == 3 and plan["objective"]["value"] <= oracle(w) * (1 + GAP) + ROUNDING
    fewest = euclidean_plan(w, objective="waypoints,euclidean")
    assert fewest["objective"]["kind"] == "waypoints,euclidean"
    assert fewest["objective"]["values"]["waypoints"] == 3.0
    assert fewest["objective"]["values"]["euclidean"] <= oracle(w) * (1 + GAP) + ROUNDING


@settings(max_examples=12, derandomize=True, deadline=None, suppress_health_check=list(HealthCheck))
@given(
    st.tuples(st.integers(5, 80), st.integers(5, 80), st.integers(5, 40), st.integers(5, 40)),
    st.tuples(st.integers(0, 100), st.integers(0, 100)),
)
def test_one_box_worlds_match_the_oracle(box: tuple[int, int, int, int], goal: tuple[int, int]) -> None:
    # Around one rectangle every segment of the shortest path obeys the side rule (docs/encoding.md).
    x, y, w_, h = box
    w = world([(x, min(x + w_, 100), y, min(y + h, 100))], goal)
    path = euclidean_shortest_path(w.robot.start, goal, w.workspace, [r for _, r in w.inflated_obstacles()])
    assume(path is not None and path.length > 0)
    plan = euclidean_plan(w, horizon=len(path.points) - 1)
    assert plan["status"] == "optimal"
    assert path.length - ROUNDING <= plan["objective"]["value"] <= path.length * (1 + GAP) + ROUNDING
