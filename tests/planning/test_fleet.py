"""Several robots under one mission: allocation, waiting in a corridor, handover, and robot–robot clearance
checked over continuous time."""

from __future__ import annotations

import copy
import itertools
import json
from typing import Any

import pytest
from conftest import ROOT, run_itmp

from itmp_cli.check.verify import verify_plan
from itmp_cli.planning.planner import Planner
from itmp_cli.planning.request import Request
from itmp_cli.spec import ast, parse_formula
from itmp_cli.world import load_world, parse_world

FLEET_SPEC = ROOT / "specs" / "fleet" / "mission.ltl"
FLEET_WORLD = ROOT / "specs" / "fleet" / "world.yaml"


def plan_json(mission: str, world_text: str, **request: Any) -> dict[str, Any]:
    world = parse_world(world_text)
    plan = Planner(ast.Mission(parse_formula(mission)), world, Request(**request)).plan()
    return plan.to_json(timing=False)


def moved(waypoints: list[dict[str, Any]], k: int) -> bool:
    a, b = waypoints[k - 1], waypoints[k]
    return (a["x"], a["y"]) != (b["x"], b["y"])


def waits_of(plan: dict[str, Any]) -> list[tuple[str, int]]:
    """(robot, k): steps k in which the robot stays where it is while another moves, before its own last move."""
    fleet = {r["id"]: r["waypoints"] for r in plan["robots"]}
    found = []
    for name, ws in fleet.items():
        last = max((k for k in range(1, len(ws)) if moved(ws, k)), default=0)
        for k in range(1, last):
            others = any(moved(o, k) for n, o in fleet.items() if n != name)
            if not moved(ws, k) and others and ws[k]["primitive"] in ("Stay", "GoTo"):
                found.append((name, k))
    return found


def without_wait(plan: dict[str, Any], robot: str, k: int) -> dict[str, Any]:
    """The plan with the robot's wait at step k left out: its later steps one earlier, a Stay at the end."""
    changed = copy.deepcopy(plan)
    entry = next(r for r in changed["robots"] if r["id"] == robot)
    ws = entry["waypoints"]
    kept = ws[:k] + ws[k + 1 :]
    last = dict(kept[-1], primitive="Stay", object=None, target=None)
    kept.append(last)
    for i, w in enumerate(kept):
        w["k"] = i
    entry["waypoints"] = kept
    for key in ("objective", "tasks", "optimality", "status"):
        changed.pop(key, None)
    return changed


def test_two_robots_swap_ends_of_a_corridor_one_waiting_at_the_bay() -> None:
    result = run_itmp("plan", FLEET_SPEC, FLEET_WORLD, "--format", "json", "--no-timing")
    assert result.returncode == 0, result.stderr
    plan = json.loads(result.stdout)
    assert [r["id"] for r in plan["robots"]] == ["r1", "r2"] and "waypoints" not in plan
    # 5000 each way, and one robot steps 400 up into the bay and back: 10800
    assert plan["objective"]["value"] == 10800.0 and plan["status"] == "optimal"
    r2 = plan["robots"][1]["waypoints"]
    assert max(w["y"] for w in r2) >= 900 or max(w["y"] for w in plan["robots"][0]["waypoints"]) >= 900
    waits = waits_of(plan)
    assert waits, "one robot must wait while the other passes the bay"
    world = load_world(FLEET_WORLD)
    formula = ast.Mission(parse_formula(FLEET_SPEC.read_text())).formula
    assert verify_plan(formula, world, plan) == []
    refused = [verify_plan(formula, world, without_wait(plan, robot, k)) for robot, k in waits]
    assert any(any(v.kind == "robots" for v in violations) for violations in refused)


CROSSING_WORLD = """
workspace: {x: [0, 4000], y: [0, 4000]}
robots:
  - {id: r1, start: [1000, 1000], size: 400}
  - {id: r2, start: [3000, 1000], size: 400}
"""


def _waypoint(k: int, x: float, y: float, primitive: str) -> dict[str, Any]:
    return {"k": k, "primitive": primitive, "object": None, "target": None, "x": x, "y": y, "theta": 0.0}


def test_robots_crossing_diagonally_are_refused_though_every_instant_is_clear() -> None:
    world = parse_world(CROSSING_WORLD)
    formula = parse_formula("true")
    crossing = {
        "robots": [
            {"id": "r1", "waypoints": [_waypoint(0, 1000, 1000, "Start"), _waypoint(1, 3000, 3000, "GoTo")]},
            {"id": "r2", "waypoints": [_waypoint(0, 3000, 1000, "Start"), _waypoint(1, 1000, 3000, "GoTo")]},
        ]
    }
    # at k = 0 and k = 1 they are 2000 apart; half-way both are at (2000, 2000)
    violations = verify_plan(formula, world, crossing)
    assert [v.kind for v in violations] == ["robots"] and violations[0].k == 1
    one_after_the_other = copy.deepcopy(crossing)
    one_after_the_other["robots"][0]["waypoints"].append(_waypoint(2, 3000, 3000, "Stay"))
    one_after_the_other["robots"][1]["waypoints"][1] = _waypoint(1, 3000, 1000, "Stay")
    one_after_the_other["robots"][1]["waypoints"].append(_waypoint(2, 1000, 3000, "GoTo"))
    assert verify_plan(formula, world, one_after_the_other) == []


def test_the_planner_keeps_crossing_robots_apart_over_the_whole_step() -> None:
    plan = plan_json("r1: F GoTo(3000, 3000)\nr2: F GoTo(1000, 3000)", CROSSING_WORLD)
    assert plan["objective"]["value"] == 8000.0  # their own Manhattan lengths: the crossing costs no length
    assert verify_plan(parse_formula("r1: F GoTo(3000, 3000)\nr2: F GoTo(1000, 3000)"), parse_world(CROSSING_WORLD), plan) == []


HANDOVER_WORLD = """
workspace: {x: [0, 8000], y: [0, 2000]}
robots:
  - {id: r1, start: [500, 1000], size: 400}
  - {id: r2, start: [7500, 1000], size: 400}
objects:
  - {id: 1, position: [1500, 1000], approach: [0]}
locations: {dock: [7000, 1000], west: [500, 1000], east: [7500, 1000]}
"""


def test_a_handover_one_robot_drops_what_another_picks_up() -> None:
    # r1 may not go east of 4000, r2 not west of it: the object crosses by a handover
    mission = "r1: PickUp[1] U DropOff[1] & G x <= 4000\nr2: F DropOff[1, dock] & G x >= 4000"
    plan = plan_json(mission, HANDOVER_WORLD)
    r1, r2 = (r["waypoints"] for r in plan["robots"])
    drop = next(w["k"] for w in r1 if w["primitive"] == "DropOff")
    pick = next(w["k"] for w in r2 if w["primitive"] == "PickUp")
    assert drop < pick
    assert r2[-1]["objects"]["1"] == [7000.0, 1000.0]
    world = parse_world(HANDOVER_WORLD)
    formula = parse_formula(mission)
    assert verify_plan(formula, world, plan) == []
    # both holding the object at once is refused
    both = copy.deepcopy(plan)
    for w in both["robots"][1]["waypoints"][drop - 1 : pick]:
        w["carrying"] = 1
    assert any("carried by r1 and r2" in v.message or "holds it" in v.message for v in verify_plan(formula, world, both))


OPEN_ROOM = """
workspace: {x: [0, 40000], y: [0, 40000]}
robots:
  - {id: a, start: [2000, 2000], size: 500}
  - {id: b, start: [38000, 2000], size: 500}
  - {id: c, start: [38000, 38000], size: 500}
  - {id: d, start: [2000, 38000], size: 500}
locations: {p1: [9000, 5000], p2: [33000, 10000], p3: [30000, 33000], p4: [6000, 29000]}
"""


def test_four_robots_four_places_allocation_is_the_brute_force_optimum() -> None:
    """The room is 40 m wide, each place lies in its own quadrant at least 24 m from every other place and
    13 m or less from some robot, and the robots start 36 m apart: a robot taking two places never beats
    the robot nearer to the second, and no robot's shortest path to a place of its quadrant comes near
    another's, so the robots cannot hinder one another. The optimum is then the best of the 24 allocations
    of one place per robot, each costed by the single-robot planner (an exact oracle here), and the
    assignment bound proves it at once."""
    world = parse_world(OPEN_ROOM)
    places = ["p1", "p2", "p3", "p4"]
    mission = " & ".join(f"F GoTo({p})" for p in places)
    plan = plan_json(mission, OPEN_ROOM)  # its time is the bench's (docs/benchmarks.md), not a test's
    assert plan["status"] == "optimal" and plan["optimality"] == "global"
    cost = {}
    for robot in world.robots:
        alone = parse_world(
            OPEN_ROOM.split("robots:")[0]
            + "robot: "
            + json.dumps({"name": robot.name, "start": list(robot.start), "size": robot.size})
            + "\nlocations: "
            + OPEN_ROOM.split("locations: ")[1]
        )
        for p in places:
            single = Planner(ast.Mission(parse_formula(f"F GoTo({p})")), alone, Request()).plan()
            cost[robot.name, p] = single.objective_value
    best = min(sum(cost[r.name, p] for r, p in zip(world.robots, order)) for order in itertools.permutations(places))
    assert plan["objective"]["value"] == pytest.approx(best)


CLUTTER = """
workspace: {x: [0, 10000], y: [0, 10000]}
robots:
  - {id: r1, start: [500, 500], size: 400}
  - {id: r2, start: [9500, 500], size: 400}
  - {id: r3, start: [5000, 9500], size: 400}
objects:
  - {id: 1, position: [2000, 3000]}
  - {id: 2, position: [8000, 3000]}
  - {id: 3, position: [5000, 7000]}
obstacles:
  - {x: [3000, 4000], y: [2000, 5000]}
  - {x: [6000, 7000], y: [2000, 5000]}
  - {x: [2000, 8000], y: [5800, 6200]}
locations: {d1: [1000, 5000], d2: [9000, 5000], d3: [5000, 4000]}
"""


def test_three_robots_six_tasks_pick_and_drop_allocation_is_planned_and_checked() -> None:
    mission = " & ".join(f"F (PickUp[{j}] & F DropOff[{j}, d{j}])" for j in (1, 2, 3))
    plan = plan_json(mission, CLUTTER, time_limit=15)  # a checked plan is the point here; docs/benchmarks.md times it
    assert plan["verified"] and plan["status"] in ("optimal", "feasible")
    # the exact geometry's split bound is reported beside it, and never above it
    assert 0 < plan["objective"]["bound"] <= plan["objective"]["value"]
    world = parse_world(CLUTTER)
    assert verify_plan(parse_formula(mission), world, plan) == []
    end = plan["robots"][0]["waypoints"][-1]["objects"]
    assert end == {"1": [1000.0, 5000.0], "2": [9000.0, 5000.0], "3": [5000.0, 4000.0]}


def test_makespan_is_the_last_step_any_robot_acts_and_a_sequence_keeps_it() -> None:
    plan = plan_json("r1: F GoTo(3000, 3000)\nr2: F GoTo(1000, 3000)", CROSSING_WORLD, objective="makespan")
    assert plan["objective"]["kind"] == "makespan,manhattan"
    fleet = [r["waypoints"] for r in plan["robots"]]
    last = max((w["k"] for ws in fleet for w in ws[1:] if w["primitive"] != "Stay"), default=0)
    assert plan["objective"]["values"]["makespan"] == last
    # the shortest plan (8000) needs a robot to wait while the other crosses; done sooner, it is longer
    shortest = plan_json("r1: F GoTo(3000, 3000)\nr2: F GoTo(1000, 3000)", CROSSING_WORLD, objective="manhattan,makespan")
    assert shortest["objective"]["values"]["manhattan"] == 8000.0
    assert last < shortest["objective"]["values"]["makespan"]
    assert plan["objective"]["values"]["manhattan"] > 8000.0


def test_unqualified_state_atoms_need_a_robot_where_there_are_several() -> None:
    world = parse_world(CROSSING_WORLD)
    from itmp_cli.binding import check_references
    from itmp_cli.errors import SpecError

    text = "F GoTo(1000, 3000) & G x <= 3500"
    with pytest.raises(SpecError, match=r"'x' does not say which robot.*x@r1"):
        check_references(ast.Mission(parse_formula(text)), world, text)
    text = "F GoTo(1000, 3000)@r_1"
    with pytest.raises(SpecError, match=r"unknown robot 'r_1'; did you mean 'r1'\?"):
        check_references(ast.Mission(parse_formula(text)), world, text)


def test_a_one_robot_world_is_a_world_of_one() -> None:
    world = load_world(ROOT / "specs" / "seed" / "world.yaml")
    assert [r.name for r in world.robots] == ["robot"] and world.robots[0] is world.robot
    # its atoms may name it, and then mean the same as unqualified ones
    assert ast.Mission(parse_formula("F GoHome@robot")).robots() == {"robot"}


BOX_IN_THE_WAY = """\
workspace: {x: [0, 6000], y: [0, 3000]}
robots:
  - {id: r1, start: [500, 1500], size: 400}
  - {id: r2, start: [500, 500], size: 400}
objects:
  - {id: 1, position: [3000, 1500], size: 400, blocks: true, approach: [0], movable: true}
locations: {a: [5500, 1500], b: [5500, 500]}
"""


def test_a_blocking_box_blocks_every_robot_until_one_carries_it() -> None:
    """r1 may carry the box along (it faces it from heading 0) or go round it; r2 drives below it.
    Every robot keeps out of the box while nobody holds it, and the checker agrees with the model."""
    mission = "F GoTo(a)@r1 & F GoTo(b)@r2"
    plan = plan_json(mission, BOX_IN_THE_WAY, solver="cpsat")
    world = parse_world(BOX_IN_THE_WAY)
    assert verify_plan(parse_formula(mission), world, plan) == []
    assert plan["objective"]["value"] == pytest.approx(10000)  # both straight: r1 carries the box along
    # Drive r1 straight through the box without picking it up: the checker refuses.
    r1 = next(r for r in plan["robots"] if r["id"] == "r1")["waypoints"]
    bad = copy.deepcopy(plan)
    for robot in bad["robots"]:
        if robot["id"] == "r1":
            robot["waypoints"] = [
                {**r1[0]},
                *[
                    {
                        **w,
                        "primitive": "GoTo",
                        "x": 5500.0,
                        "y": 1500.0,
                        "carrying": None,
                        "object": None,
                        "target": [5500.0, 1500.0],
                        "objects": r1[0]["objects"],
                    }
                    for w in r1[1:2]
                ],
                *[
                    {
                        **w,
                        "primitive": "Stay",
                        "x": 5500.0,
                        "y": 1500.0,
                        "carrying": None,
                        "object": None,
                        "target": None,
                        "objects": r1[0]["objects"],
                    }
                    for w in r1[2:]
                ],
            ]
    bad.pop("tasks", None)
    kinds = [v.message for v in verify_plan(parse_formula(mission), world, bad)]
    assert any("runs into object 1, which blocks" in m for m in kinds), kinds
