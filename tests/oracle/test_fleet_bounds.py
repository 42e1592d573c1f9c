"""The fleet's exact geometry for pick-and-drop missions: the path-cover bound never exceeds a plan the
solver finds without it, the first plan passes the checker, and a plan that meets the bound is proven."""

from __future__ import annotations

import random

import pytest

from itmp_cli.check.verify import verify_plan
from itmp_cli.oracle.allocation import allocation
from itmp_cli.planning.attempt import HorizonSolver
from itmp_cli.planning.lazy import Solving
from itmp_cli.planning.planner import Planner
from itmp_cli.planning.prior import Prior
from itmp_cli.planning.request import Request
from itmp_cli.planning.search import search
from itmp_cli.spec import ast, parse_formula
from itmp_cli.world import parse_world


def length(traces: dict) -> float:
    return sum(abs(b.x - a.x) + abs(b.y - a.y) for ws in traces.values() for a, b in zip(ws, ws[1:]))


def as_plan(traces: dict) -> dict:
    return {
        "objective": {"kind": "manhattan", "value": length(traces)},
        "robots": [{"id": name, "waypoints": [w.to_json() for w in ws]} for name, ws in traces.items()],
    }


def small_fleet(seed: int) -> tuple[str, str]:
    """Two robots, one or two pick-and-drop tasks (and on some seeds a go-to or a GoHome), one or two boxes."""
    rng = random.Random(seed)
    boxes = []
    while len(boxes) < 1 + seed % 2:
        x, y = rng.randrange(12, 26) * 100, rng.randrange(5, 20) * 100
        boxes.append((x, x + rng.randrange(2, 6) * 100, y, y + rng.randrange(2, 8) * 100))
    taken = [(500, 500), (3500, 2500)]

    def clear(p: tuple[int, int]) -> bool:
        room = all(abs(p[0] - q[0]) + abs(p[1] - q[1]) >= 900 for q in taken)
        return room and all(not (x0 - 500 < p[0] < x1 + 500 and y0 - 500 < p[1] < y1 + 500) for x0, x1, y0, y1 in boxes)

    def draw() -> tuple[int, int]:
        while True:
            p = (rng.randrange(6, 35) * 100, rng.randrange(6, 25) * 100)
            if clear(p):
                taken.append(p)
                return p

    tasks = 1 + seed % 2
    objects = [draw() for _ in range(tasks)]
    targets = [draw() for _ in range(tasks)]
    world = (
        "workspace: {x: [0, 4000], y: [0, 3000]}\n"
        "robots:\n  - {id: r1, start: [500, 500], size: 400}\n  - {id: r2, start: [3500, 2500], size: 400}\n"
        f"objects: [{', '.join(f'{{id: {j}, position: [{x}, {y}]}}' for j, (x, y) in enumerate(objects, 1))}]\n"
        f"obstacles: [{', '.join(f'{{x: [{a}, {b}], y: [{c}, {d}]}}' for a, b, c, d in boxes)}]\n"
        f"locations: {{{', '.join(f't{j}: [{x}, {y}]' for j, (x, y) in enumerate(targets, 1))}}}\n"
    )
    forms = ["F (PickUp[{j}] & F DropOff[{j}, t{j}])", "PickUp[{j}] U DropOff[{j}, t{j}]"]
    parts = [forms[(seed + j) % 2].format(j=j) for j in range(1, tasks + 1)]
    extra = ["", " & F GoHome", " & F GoTo(2000, 2800)"][seed % 3]
    return " & ".join(parts) + extra, world


@pytest.mark.parametrize("seed", range(6))
def test_the_bound_is_below_the_solvers_plans_and_the_first_plan_passes_the_checker(seed: int) -> None:
    text, world_text = small_fleet(seed)
    world = parse_world(world_text)
    mission = ast.Mission(parse_formula(text))
    found = allocation(mission, world)
    assert found is not None and found.bound > 0
    if found.first is not None:
        assert verify_plan(mission.formula, world, as_plan(found.first)) == []
        assert length(found.first) >= found.bound - 1e-6
    # the solver's plans with no bound and no first plan: from horizon 1, as before exact geometry knew fleets
    request = Request(time_limit=30)
    solving = Solving(request.solver, request.time_limit, lambda _msg: None, None)
    horizons = HorizonSolver(mission, world, request, request.objectives(), Prior(), solving)
    outcome = search(horizons, None, 16)
    assert outcome.best.result.status.has_plan
    assert found.bound <= outcome.best.scores[0] + 1e-6, (text, found.bound, outcome.best.scores[0])


APART = """
workspace: {x: [0, 4000], y: [0, 4000]}
robots:
  - {id: r1, start: [500, 500], size: 400}
  - {id: r2, start: [500, 3500], size: 400}
objects:
  - {id: 1, position: [1500, 500]}
  - {id: 2, position: [1500, 3500]}
locations: {t1: [3500, 500], t2: [3500, 3500]}
"""


def test_robots_each_with_its_own_task_are_proven_optimal_by_the_bound_without_a_solver() -> None:
    """Each robot 800 to face its object and 2000 to carry it: 5600, which the split bound proves."""
    mission = ast.Mission(parse_formula("F (PickUp[1] & F DropOff[1, t1]) & F (PickUp[2] & F DropOff[2, t2])"))
    plan = Planner(mission, parse_world(APART), Request()).plan().to_json(timing=False)
    assert plan["objective"]["value"] == 5600.0 and plan["objective"]["bound"] == 5600.0
    assert plan["optimality"] == "global" and plan["solver"]["used"] is False


def test_when_every_task_comes_before_all_robots_go_home_the_bound_counts_the_way_home() -> None:
    world = parse_world(APART)
    chained = "PickUp[1] U DropOff[1, t1] U GoHome & PickUp[2] U DropOff[2, t2] U GoHome"
    found = allocation(ast.Mission(parse_formula(chained)), world)
    assert found is not None and found.bound == 5600.0 + 2 * 2800.0  # back from (3300, y) to (500, y)
    plan = Planner(ast.Mission(parse_formula(chained)), world, Request()).plan().to_json(timing=False)
    assert plan["objective"]["value"] == 11200.0 and plan["optimality"] == "global"
    # F GoHome beside the tasks may come first (a GoTo of length 0 at home): no way home is counted
    loose = "F (PickUp[1] & F DropOff[1, t1]) & F (PickUp[2] & F DropOff[2, t2]) & F GoHome"
    found = allocation(ast.Mission(parse_formula(loose)), world)
    assert found is not None and found.bound == 5600.0


def test_a_drop_off_qualified_for_one_robot_is_costed_for_that_robot_only() -> None:
    world = parse_world(APART)
    free = allocation(ast.Mission(parse_formula("F (PickUp[1] & F DropOff[1, t1])")), world)
    bound_to_r2 = allocation(ast.Mission(parse_formula("F (PickUp[1] & F DropOff[1, t1]@r2)")), world)
    assert free is not None and bound_to_r2 is not None
    assert free.bound == 2800.0  # r1: 800 to face object 1, 2000 to carry it
    # r2 has to come all the way down: its start is 3000 above the row of object 1 and t1
    assert bound_to_r2.bound >= free.bound + 2000.0
    assert bound_to_r2.first is not None and bound_to_r2.bound <= length(bound_to_r2.first)
    assert [w.primitive for w in bound_to_r2.first["r2"]].count("DropOff") == 1
