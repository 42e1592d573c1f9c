"""The independent checker: hand-written plans, mutations of the seed plan, and the evaluator on tiny traces."""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from itmp_cli.check.formula import _MEANINGS
from itmp_cli.check.verify import Violation, trace_tasks, truth_values, verify_plan
from itmp_cli.spec import ast
from itmp_cli.spec.parser import parse_formula
from itmp_cli.world import World, load_world, parse_world

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
SEED_WORLD = load_world(ROOT / "specs" / "seed" / "world.yaml")
SEED_MISSION = parse_formula((ROOT / "specs" / "seed" / "mission.ltl").read_text())
MOVABLE_SEED_WORLD = parse_world(
    (ROOT / "specs" / "seed" / "world.yaml").read_text().replace("approach: [0]}", "approach: [0], movable: true}")
)
"""The seed world whose object a plan may move though the mission does not name it: for missions about other things."""


def load_plan(name: str) -> dict[str, Any]:
    return json.loads((DATA / name).read_text())


@pytest.fixture
def seed_plan() -> dict[str, Any]:
    return load_plan("seed_plan.json")


def seed_violations(plan: Any, mission: str | None = None, world: World = SEED_WORLD) -> list[Violation]:
    """Violations of a (mutated) plan; its tasks list, which a mutation leaves stale, is left out."""
    formula = SEED_MISSION if mission is None else parse_formula(mission)
    if isinstance(plan, dict):
        plan = {key: value for key, value in plan.items() if key != "tasks"}
    return verify_plan(formula, world, plan)


def test_a_tasks_list_that_lies_is_rejected(seed_plan: dict[str, Any]) -> None:
    assert verify_plan(SEED_MISSION, SEED_WORLD, seed_plan) == []
    seed_plan["tasks"][2]["k"] = 7
    (lie,) = verify_plan(SEED_MISSION, SEED_WORLD, seed_plan)
    assert lie.kind == "tasks" and "GoHome @ 8" in lie.message


def only(violations: list[Violation], kind: str) -> list[Violation]:
    return [v for v in violations if v.kind == kind]


def set_pose(plan: dict[str, Any], k: int, x: float, y: float) -> None:
    """Move waypoint k (and its GoTo target) so a mutation stays self-consistent."""
    wp = plan["waypoints"][k]
    wp["x"], wp["y"] = x, y
    if wp["primitive"] == "GoTo":
        wp["target"] = [x, y]


# --------------------------------------------------------------------------- the hand-written plans


def test_seed_plan_verifies_clean(seed_plan: dict[str, Any]) -> None:
    assert seed_violations(seed_plan) == []


def test_seed_plan_length_is_the_worked_example(seed_plan: dict[str, Any]) -> None:
    wps = seed_plan["waypoints"]
    legs = [abs(b["x"] - a["x"]) + abs(b["y"] - a["y"]) for a, b in zip(wps, wps[1:])]
    assert (legs[0], sum(legs[1:4]), sum(legs[4:])) == (8700, 13000, 20800)
    assert sum(legs) == seed_plan["objective"]["value"] == 42500


def test_seed_plan_tasks_list_is_what_the_checker_derives(seed_plan: dict[str, Any]) -> None:
    derived = trace_tasks(SEED_MISSION, SEED_WORLD, seed_plan)
    assert derived == [(t["k"], t["task"]) for t in seed_plan["tasks"]]
    assert derived == [(2, "PickUp[1]"), (5, "DropOff[1, (-4000, 4000)]"), (8, "GoHome")]


def test_slides_cplex_plan_crosses_the_wall() -> None:
    plan = load_plan("slides_cplex_plan.json")
    violations = seed_violations(plan)
    assert [v.kind for v in violations] == ["collision"]
    assert violations[0].k == 6
    assert "step 5 -> 6" in violations[0].message and "'wall'" in violations[0].message


def test_slides_cplex_segment_really_enters_the_inflated_wall() -> None:
    """Independent geometry: the midpoint of (-4300, 4000) -> (3250, 350) is deep inside the inflated wall."""
    (x0, y0), (x1, y1) = (-4300, 4000), (3250, 350)
    mid = ((x0 + x1) / 2, (y0 + y1) / 2)
    assert -5300 < mid[0] < 3250 and 350 < mid[1] < 3450
    # The slides' right-of rule takes max of the endpoints' x, which accepts this segment; min rejects it.
    assert max(x0, x1) >= 2950 + 300 and not min(x0, x1) >= 2950 + 300


def test_slides_cplex_plan_meets_the_mission_and_objective() -> None:
    plan = load_plan("slides_cplex_plan.json")
    assert trace_tasks(SEED_MISSION, SEED_WORLD, plan) == [(t["k"], t["task"]) for t in plan["tasks"]]
    assert only(seed_violations(plan), "spec") == only(seed_violations(plan), "objective") == []


# --------------------------------------------------------------------------- mutations of the seed plan


def test_waypoint_in_the_obstacle_collides(seed_plan: dict[str, Any]) -> None:
    set_pose(seed_plan, 6, 0.0, 2000.0)
    collisions = only(seed_violations(seed_plan), "collision")
    assert {v.k for v in collisions} == {6, 7}
    assert any("step 5 -> 6" in v.message and "'wall'" in v.message for v in collisions)


def test_grazing_the_inflated_wall_by_less_than_tolerance_is_allowed(seed_plan: dict[str, Any]) -> None:
    set_pose(seed_plan, 6, 3249.995, 3450.0)
    set_pose(seed_plan, 7, 3249.995, -2000.0)
    assert seed_violations(seed_plan) == []


def test_entering_the_inflated_wall_beyond_tolerance_collides(seed_plan: dict[str, Any]) -> None:
    set_pose(seed_plan, 6, 3249.9, 3450.0)
    set_pose(seed_plan, 7, 3249.9, -2000.0)
    seed_plan["objective"]["value"] = 42499.8
    violations = seed_violations(seed_plan)
    assert [v.kind for v in violations] == ["collision"]
    assert "step 6 -> 7" in violations[0].message and "'wall'" in violations[0].message


def test_pickup_before_reaching_the_object_is_a_primitive_violation(seed_plan: dict[str, Any]) -> None:
    wps = seed_plan["waypoints"]
    wps[1], wps[2] = wps[2], wps[1]
    wps[1]["k"], wps[2]["k"] = 1, 2
    primitive = only(seed_violations(seed_plan), "primitive")
    assert any("step 0 -> 1 (PickUp[1]) is not posed in front of object 1" in v.message for v in primitive)
    assert any("step 0 -> 1 (PickUp[1]) moves the robot" in v.message for v in primitive)
    assert any("step 1 -> 2 (GoTo) changes what the robot holds" in v.message for v in primitive)


def test_dropoff_before_pickup_is_a_primitive_violation(seed_plan: dict[str, Any]) -> None:
    wp = seed_plan["waypoints"][2]
    wp["primitive"], wp["carrying"] = "DropOff", None
    for later in seed_plan["waypoints"][3:5]:
        later["carrying"] = None
    primitive = only(seed_violations(seed_plan), "primitive")
    assert any("step 1 -> 2 (DropOff[1]) starts empty-handed, not carrying object 1" in v.message for v in primitive)


def test_tasks_in_the_wrong_order_fail_the_chain(seed_plan: dict[str, Any]) -> None:
    violations = seed_violations(seed_plan, "DropOff[1] U PickUp[1] U GoHome")
    assert [v.kind for v in violations] == ["spec"]
    assert "task chain: PickUp[1] is never achieved after DropOff[1] at k=5" in violations[0].message


def test_dropping_the_object_elsewhere_fails_the_dropoff_task(seed_plan: dict[str, Any]) -> None:
    set_pose(seed_plan, 4, -4300.0, 3700.0)
    seed_plan["waypoints"][5]["y"] = 3700.0
    seed_plan["waypoints"][5]["target"] = [-4000.0, 3700.0]
    for wp in seed_plan["waypoints"][4:]:
        wp["objects"]["1"] = [-4000.0, 3700.0]
    seed_plan["objective"]["value"] = 41900.0
    violations = seed_violations(seed_plan)
    assert [v.kind for v in violations] == ["spec"]
    assert "task chain: DropOff[1, (-4000, 4000)] is never achieved after PickUp[1] at k=2" in violations[0].message


def test_teleported_carried_object_is_an_object_violation(seed_plan: dict[str, Any]) -> None:
    seed_plan["waypoints"][3]["objects"]["1"] = [0.0, 0.0]
    violations = seed_violations(seed_plan)
    assert [(v.k, v.kind) for v in violations] == [(3, "object")]
    assert "object 1 is carried at k=3, so it must be at (4000, 3450)" in violations[0].message


def test_uncarried_object_that_moves_is_an_object_violation(seed_plan: dict[str, Any]) -> None:
    for wp in seed_plan["waypoints"][7:]:
        wp["objects"]["1"] = [-3000.0, 4000.0]
    violations = seed_violations(seed_plan, "F GoHome", MOVABLE_SEED_WORLD)
    assert [(v.k, v.kind) for v in violations] == [(7, "object")]
    assert "moves from (-4000, 4000) to (-3000, 4000) in step 6 -> 7 without being carried" in violations[0].message


def test_wrong_reported_objective(seed_plan: dict[str, Any]) -> None:
    seed_plan["objective"]["value"] = 40000.0
    violations = seed_violations(seed_plan)
    assert [(v.k, v.kind) for v in violations] == [(-1, "objective")]
    assert "reports manhattan 40000 but its waypoints give 42500" in violations[0].message


def test_objective_waypoints_and_feasible(seed_plan: dict[str, Any]) -> None:
    seed_plan["objective"] = {"kind": "waypoints", "value": 6.0}
    assert seed_violations(seed_plan) == []
    seed_plan["objective"] = {"kind": "feasible", "value": 0.0}
    assert seed_violations(seed_plan) == []
    seed_plan["objective"] = {"kind": "waypoints", "value": 8.0}
    assert [v.kind for v in seed_violations(seed_plan)] == ["objective"]


def test_robot_moving_during_pickup_is_a_primitive_violation(seed_plan: dict[str, Any]) -> None:
    seed_plan["waypoints"][2]["x"] = 3600.0
    primitive = only(seed_violations(seed_plan), "primitive")
    assert [v.k for v in primitive] == [2]
    assert "step 1 -> 2 (PickUp[1]) moves the robot from (3700, -1000) to (3600, -1000)" in primitive[0].message


def test_pickup_with_a_heading_outside_the_approach_list(seed_plan: dict[str, Any]) -> None:
    for wp in seed_plan["waypoints"][1:3]:
        wp["theta"] = 90.0
    primitive = only(seed_violations(seed_plan), "primitive")
    assert any("faces 90, not a heading of object 1's approach list [0]" in v.message for v in primitive)


def test_pose_outside_the_workspace(seed_plan: dict[str, Any]) -> None:
    set_pose(seed_plan, 7, 3250.0, -2100.0)
    seed_plan["objective"]["value"] = 42700.0
    violations = seed_violations(seed_plan)
    assert [(v.k, v.kind) for v in violations] == [(7, "workspace")]
    assert "(3250, -2100) (k=7) is outside the workspace" in violations[0].message


def test_waypoint_zero_must_be_the_start(seed_plan: dict[str, Any]) -> None:
    seed_plan["waypoints"][0]["theta"] = 90.0
    assert any(v.k == 0 and "not the start (-4000, -2000) facing 0" in v.message for v in seed_violations(seed_plan))


def test_object_ids_must_match_the_world(seed_plan: dict[str, Any]) -> None:
    seed_plan["waypoints"][3]["objects"]["2"] = [0.0, 0.0]
    violations = seed_violations(seed_plan)
    assert [(v.k, v.kind) for v in violations] == [(3, "object")]
    assert "lists objects [1, 2], the world has [1]" in violations[0].message


def _drop(key: str) -> Callable[[dict[str, Any]], Any]:
    def mutate(plan: dict[str, Any]) -> dict[str, Any]:
        del plan[key]
        return plan

    return mutate


def _edit_waypoint(k: int, key: str, value: Any) -> Callable[[dict[str, Any]], Any]:
    def mutate(plan: dict[str, Any]) -> dict[str, Any]:
        plan["waypoints"][k][key] = value
        return plan

    return mutate


def _swap_waypoints(plan: dict[str, Any]) -> dict[str, Any]:
    wps = plan["waypoints"]
    wps[3], wps[4] = wps[4], wps[3]
    return plan


def _set(key: str, value: Any) -> Callable[[dict[str, Any]], Any]:
    def mutate(plan: dict[str, Any]) -> dict[str, Any]:
        plan[key] = value
        return plan

    return mutate


MALFORMED = {
    "not an object": lambda plan: [plan],
    "no waypoints": _drop("waypoints"),
    "horizon not an int": _set("horizon", "8"),
    "no waypoint at all": _set("waypoints", []),
    "waypoints not a list": _set("waypoints", {"0": {}}),
    "unknown objective": _set("objective", {"kind": "fastest", "value": 1.0}),
    "objective without value": _set("objective", {"kind": "manhattan"}),
    "k out of order": _swap_waypoints,
    "k renumbered": _edit_waypoint(3, "k", 4),
    "x is text": _edit_waypoint(2, "x", "3700"),
    "x is NaN": _edit_waypoint(2, "x", float("nan")),
    "x is bool": _edit_waypoint(2, "x", True),
    "unknown primitive": _edit_waypoint(2, "primitive", "Grab"),
    "start is not first": _edit_waypoint(0, "primitive", "GoTo"),
    "pickup without object": _edit_waypoint(2, "object", None),
    "goto with object": _edit_waypoint(1, "object", 1),
    "carrying is text": _edit_waypoint(3, "carrying", "1"),
    "objects keyed by name": _edit_waypoint(1, "objects", {"one": [4000.0, -1000.0]}),
    "object position not a pair": _edit_waypoint(1, "objects", {"1": [4000.0]}),
    "target not a pair": _edit_waypoint(1, "target", 3700.0),
    "waypoint not an object": lambda plan: {**plan, "waypoints": [plan["waypoints"][0], 7, *plan["waypoints"][2:]]},
    "waypoint lacks a key": lambda plan: (plan["waypoints"][5].pop("x"), plan)[1],
    "pickup lacks its object": lambda plan: (plan["waypoints"][2].pop("object"), plan)[1],
    "bound is text": lambda plan: (plan["objective"].update(bound="42500"), plan)[1],
}


@pytest.mark.parametrize("mutate", MALFORMED.values(), ids=MALFORMED.keys())
def test_malformed_plan_is_a_format_violation(seed_plan: dict[str, Any], mutate: Callable[[dict[str, Any]], Any]) -> None:
    plan = mutate(copy.deepcopy(seed_plan))
    violations = seed_violations(plan)
    assert len(violations) == 1 and violations[0].kind == "format"
    with pytest.raises(ValueError):
        trace_tasks(SEED_MISSION, SEED_WORLD, plan)


def test_mission_naming_things_the_world_lacks(seed_plan: dict[str, Any]) -> None:
    messages = [v.message for v in seed_violations(seed_plan, "F PickUp[2] & F at(nowhere) & G !in(lake)")]
    assert messages == [
        "the mission mentions location 'nowhere', which the world does not have",
        "the mission mentions object 2, which the world does not have",
        "the mission mentions region 'lake', which the world does not have",
    ]


def test_spec_messages_descend_into_the_failing_part(seed_plan: dict[str, Any]) -> None:
    (always,) = seed_violations(seed_plan, "F GoHome & G x <= 3500", MOVABLE_SEED_WORLD)
    assert (always.k, always.kind) == (1, "spec")
    assert "G x <= 3500 fails at k=1: x <= 3500 is false at k=1" in always.message
    (event,) = seed_violations(seed_plan, "GoHome", MOVABLE_SEED_WORLD)
    assert "task atoms are events" in event.message
    (never,) = seed_violations(seed_plan, "PickUp[1] U GoTo(dock)")
    assert "task chain: GoTo(dock) is never achieved after PickUp[1] at k=2" in never.message


# --------------------------------------------------------------------------- the evaluator on tiny traces


TINY = parse_world(
    """
workspace: {x: [-100, 100], y: [-100, 100]}
robot: {start: [0, 0], size: 2}
objects: [{id: 1, position: [10, 0], approach: [0]}]
locations: {a: [1, 0]}
regions: {r: {x: [0, 2], y: [-1, 1]}}
"""
)


def waypoint(
    k: int,
    primitive: str,
    x: float,
    y: float = 0.0,
    *,
    theta: float = 0.0,
    obj: int | None = None,
    carrying: int | None = None,
    obj_at: tuple[float, float] = (10.0, 0.0),
) -> dict[str, Any]:
    return {
        "carrying": carrying,
        "k": k,
        "object": obj,
        "objects": {"1": list(obj_at)},
        "primitive": primitive,
        "target": None,
        "theta": theta,
        "x": x,
        "y": y,
    }


def trace_plan(waypoints: list[dict[str, Any]]) -> dict[str, Any]:
    return {"horizon": len(waypoints) - 1, "objective": {"kind": "feasible", "value": 0.0}, "waypoints": waypoints}


def line_plan(xs: list[float]) -> dict[str, Any]:
    """GoTo steps along the x axis through xs; xs[0] is the start."""
    return trace_plan([waypoint(k, "Start" if k == 0 else "GoTo", float(x)) for k, x in enumerate(xs)])


def truth(text: str, xs: list[float], world: World = TINY) -> list[bool]:
    return truth_values(parse_formula(text), world, line_plan(xs))


T, F = True, False


def test_line_plans_are_valid_traces() -> None:
    assert verify_plan(parse_formula("true"), TINY, line_plan([0, 1, 2, 3])) == []


@pytest.mark.parametrize(
    ("text", "xs", "expected"),
    [
        ("true", [0, 1], [T, T]),
        ("false", [0, 1], [F, F]),
        ("at(1, 0)", [0, 1, 2], [F, T, F]),
        ("at(a)", [0, 1, 2], [F, T, F]),
        ("home", [0, 1, 0], [T, F, T]),
        ("in(r)", [0, 1, 2, 3, 2.005], [T, T, T, F, T]),
        ("!at(1, 0)", [0, 1, 2], [T, F, T]),
        ("x >= 1 & x <= 1", [0, 1, 2], [F, T, F]),
        ("at(0, 0) | at(2, 0)", [0, 1, 2], [T, F, T]),
        ("x >= 1 -> x >= 2", [0, 1, 2], [T, F, T]),
        ("x >= 1 <-> x >= 2", [0, 1, 2], [T, F, T]),
        ("X at(1, 0)", [0, 1, 2], [T, F, F]),
        ("X true", [0, 1, 2], [T, T, F]),
        ("Y true", [0, 1, 2], [F, T, T]),
        ("Y at(0, 0)", [0, 1, 2], [F, T, F]),
        ("G x >= 1", [0, 1, 2], [F, T, T]),
        ("F at(1, 0)", [0, 1, 2], [T, T, F]),
        ("F[2, 3] at(3, 0)", [0, 1, 2, 3, 4, 5], [T, T, F, F, F, F]),
        ("G[1, 2] x >= 2", [0, 1, 2, 3, 4, 5], [F, T, T, T, T, T]),
        ("x <= 1 U at(2, 0)", [0, 1, 2, 3], [T, T, T, F]),
        ("true U[1, 2] at(3, 0)", [0, 1, 2, 3, 4], [F, T, T, F, F]),
        ("x >= 1 S at(1, 0)", [0, 1, 2, 3], [F, T, T, T]),
        ("x >= 1 S at(1, 0)", [0, 1, 0, 2], [F, T, F, F]),
        ("true S[1, 2] at(1, 0)", [0, 1, 2, 3, 4], [F, F, T, T, F]),
        ("Last at(2, 0)", [0, 1, 2], [T, T, T]),
        ("Last at(2, 0)", [0, 2, 1], [F, F, F]),
        ("2 * x - y / 2 = 4", [0, 2], [F, T]),
        ("theta = 0 & obj[1].x = 10 & obj[1].y = 0", [0, 1], [T, T]),
    ],
)
def test_operators(text: str, xs: list[float], expected: list[bool]) -> None:
    assert truth(text, xs) == expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("next(x) - x <= 1", [T, T, T]),  # at K, next(x) stutters to x
        ("G (next(x) - x <= 1)", [T, T, T]),
        ("x - prev(x) >= 1", [F, T, T]),  # at 0, prev(x) stutters to x
        ("next(next(x)) = 2", [T, T, T]),
        ("prev(x) = 1", [F, F, T]),
    ],
)
def test_stuttering_terms(text: str, expected: list[bool]) -> None:
    assert truth(text, [0, 1, 2]) == expected


@pytest.mark.parametrize(
    ("relation", "holds"),
    [
        ("x <= 4.995", T),
        ("x <= 4.98", F),
        ("x > 4.98", T),
        ("x > 4.995", F),
        ("x >= 5.005", T),
        ("x >= 5.02", F),
        ("x < 5.02", T),
        ("x < 5.005", F),
        ("x = 5.005", T),
        ("x = 4.995", T),
        ("x = 5.02", F),
        ("x != 5.02", T),
        ("x != 4.995", F),
    ],
)
def test_tolerance_table(relation: str, holds: bool) -> None:
    assert truth(relation, [0, 5])[1] is holds


@pytest.mark.parametrize("pair", [("<=", ">"), (">=", "<"), ("=", "!=")])
@pytest.mark.parametrize("offset", [-0.02, -0.01, -0.005, 0.0, 0.005, 0.01, 0.02])
def test_relation_and_negation_are_exact_complements(pair: tuple[str, str], offset: float) -> None:
    op, negation = pair
    threshold = 5 + offset
    assert [not v for v in truth(f"x {op} {threshold!r}", [0, 5])] == truth(f"x {negation} {threshold!r}", [0, 5])


@pytest.mark.parametrize(
    ("xs", "expected"),
    [
        ([0, 1, 2, 3], True),
        ([0, 1, 1, 2, 2, 3], True),
        ([0, 2, 1, 3], False),
        ([0, 1, 3, 2], False),
        ([0, 1, 2], False),
    ],
)
def test_task_chain_needs_strictly_increasing_instants(xs: list[float], expected: bool) -> None:
    assert truth("GoTo(1, 0) U GoTo(2, 0) U GoTo(3, 0)", xs)[0] is expected


def test_task_chain_with_one_task_twice_needs_two_visits() -> None:
    assert truth("GoTo(1, 0) U GoTo(1, 0)", [0, 1])[0] is False
    assert truth("GoTo(1, 0) U GoTo(1, 0)", [0, 1, 1])[0] is True


def test_only_a_bare_task_makes_a_chain() -> None:
    assert truth("GoTo(1, 0) U GoTo(2, 0)", [0, 1, 2]) == [T, T, F]
    assert truth("(GoTo(1, 0) & true) U GoTo(2, 0)", [0, 1, 2]) == [F, T, T]
    assert truth("!GoTo(1, 0) U GoTo(2, 0)", [0, 1, 2]) == [F, F, T]


def test_bounded_task_chain_counts_steps_after_the_task() -> None:
    assert truth("GoTo(1, 0) U[1, 2] GoTo(3, 0)", [0, 1, 2, 3])[0] is True
    assert truth("GoTo(1, 0) U[1, 2] GoTo(3, 0)", [0, 1, 2, 2, 3])[0] is False


def test_task_atoms_are_events_never_true_at_zero() -> None:
    assert truth("GoTo(0, 0)", [0, 0]) == [F, T]
    assert truth("GoHome", [0, 1, 0]) == [F, F, T]


def pick_and_drop() -> dict[str, Any]:
    """Go in front of object 1, pick it, carry it to (6, 0), drop it."""
    return trace_plan(
        [
            waypoint(0, "Start", 0.0),
            waypoint(1, "GoTo", 9.0),
            waypoint(2, "PickUp", 9.0, obj=1, carrying=1),
            waypoint(3, "GoTo", 5.0, carrying=1, obj_at=(6.0, 0.0)),
            waypoint(4, "DropOff", 5.0, obj=1, obj_at=(6.0, 0.0)),
            waypoint(5, "Stay", 5.0, obj_at=(6.0, 0.0)),
        ]
    )


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("carrying[1]", [F, F, T, T, F, F]),
        ("PickUp[1]", [F, F, T, F, F, F]),
        ("DropOff[1]", [F, F, F, F, T, F]),
        ("DropOff[1, (6, 0)]", [F, F, F, F, T, F]),
        ("DropOff[1, (5, 0)]", [F] * 6),
        ("GoTo(9, 0)", [F, T, F, F, F, F]),
        ("PickUp[1] U DropOff[1, (6, 0)]", [T, T, T, F, F, F]),
        ("!carrying[1] U PickUp[1]", [T, T, T, F, F, F]),
    ],
)
def test_object_atoms(text: str, expected: list[bool]) -> None:
    assert truth_values(parse_formula(text), TINY, pick_and_drop()) == expected


def test_pick_and_drop_is_a_valid_plan() -> None:
    assert verify_plan(parse_formula("PickUp[1] U DropOff[1, (6, 0)]"), TINY, pick_and_drop()) == []


def test_stay_must_not_change_anything() -> None:
    plan = pick_and_drop()
    plan["waypoints"][5]["theta"] = 90.0
    (violation,) = verify_plan(parse_formula("F carrying[1]"), TINY, plan)
    assert (violation.k, violation.kind) == (5, "primitive")
    assert "step 4 -> 5 (Stay) turns the robot from 0 to 90" in violation.message


def test_pickup_of_an_object_the_world_lacks(seed_plan: dict[str, Any]) -> None:
    seed_plan["waypoints"][2]["object"] = 7
    primitive = only(seed_violations(seed_plan), "primitive")
    assert any("step 1 -> 2 (PickUp[7]) handles object 7, which the world does not have" in v.message for v in primitive)


def test_object_keys_with_a_leading_zero_are_refused(seed_plan: dict[str, Any]) -> None:
    # Regression (issue 14, item 6): "1" and "01" both meant object 1, and one overwrote the other.
    seed_plan["waypoints"][0]["objects"]["01"] = [0.0, 0.0]
    problems = verify_plan(SEED_MISSION, SEED_WORLD, seed_plan)
    assert problems and "no leading zero" in str(problems[0])


def test_every_kind_of_formula_node_has_a_meaning() -> None:
    # The evaluator dispatches on a node's exact class: a kind of node it does not know would reach no rule.
    # Only the language's own nodes: the model has nodes of its own (model/desugar.py) that no plan's mission holds.
    def concrete(cls: type) -> set[type]:
        kinds = [c for c in cls.__subclasses__() if c.__module__ == ast.__name__]
        return {cls} if not kinds else set().union(*(concrete(c) for c in kinds))

    assert concrete(ast.Formula) == set(_MEANINGS)


# --------------------------------------------------------------------------- objects move when the mission asks


def test_a_plan_that_moves_an_object_the_mission_does_not_name_is_refused_at_its_pickup(seed_plan: dict[str, Any]) -> None:
    (violation,) = seed_violations(seed_plan, "F GoHome")
    assert (violation.k, violation.kind) == (2, "pickup")
    assert "PickUp[1]: the mission names no task or term of object 1, so it is never moved" in violation.message
    assert "movable: true" in violation.message
    assert seed_violations(seed_plan, "F GoHome", MOVABLE_SEED_WORLD) == []


def test_a_second_pickup_beyond_the_missions_count_is_refused() -> None:
    plan = trace_plan(
        [
            waypoint(0, "Start", 0.0),
            waypoint(1, "GoTo", 9.0),
            waypoint(2, "PickUp", 9.0, obj=1, carrying=1),
            waypoint(3, "GoTo", 5.0, carrying=1, obj_at=(6.0, 0.0)),
            waypoint(4, "DropOff", 5.0, obj=1, obj_at=(6.0, 0.0)),
            waypoint(5, "PickUp", 5.0, obj=1, carrying=1, obj_at=(6.0, 0.0)),
            waypoint(6, "DropOff", 5.0, obj=1, obj_at=(6.0, 0.0)),
        ]
    )
    (violation,) = verify_plan(parse_formula("F carrying[1]"), TINY, plan)
    assert (violation.k, violation.kind) == (5, "pickup")
    assert "it is pick-up 2 of object 1, and the mission asks for at most 1" in violation.message
    assert verify_plan(parse_formula("F DropOff[1] & F DropOff[1, (6, 0)]"), TINY, plan) == []


def test_the_tasks_list_shows_a_drop_off_the_mission_does_not_name() -> None:
    plan = pick_and_drop()
    assert trace_tasks(parse_formula("F PickUp[1]"), TINY, plan) == [(2, "PickUp[1]"), (4, "DropOff[1]")]
    # a drop-off the mission names is listed once, as the mission writes it
    assert trace_tasks(parse_formula("F DropOff[1, (6, 0)]"), TINY, plan) == [(2, "PickUp[1]"), (4, "DropOff[1, (6, 0)]")]
