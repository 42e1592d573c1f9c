"""Task chains under the rule that objects move only when the mission asks: a later pick-up finds its object
where the chain left it, so the chain's exact legs are the bound and the first plan at once."""

from __future__ import annotations

import itertools
import math
import sys
from pathlib import Path

import pytest
from conftest import ROOT
from hypothesis import HealthCheck, event, given, reject, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from itmp_cli.oracle.bounds import chain_stages, stages_cost
from itmp_cli.oracle.geometry import distance_table
from itmp_cli.plan import Objective, manhattan_length
from itmp_cli.planning.planner import Planner
from itmp_cli.planning.prior import compute_prior
from itmp_cli.planning.request import Request
from itmp_cli.spec import ast, load_formula, parse_formula
from itmp_cli.world import World, load_world

sys.path.insert(0, str(Path(__file__).parent))

from warehouse import in_order, warehouse  # noqa: E402

cells = st.integers(1, 18).map(lambda c: c * 500)
points = st.tuples(cells, cells)


def _world(objects, targets, goals, obstacles, movable) -> World:
    try:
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
    except ValidationError:
        reject()


def _every_pose_choice(world: World, stages: list[list[tuple[float, float]]]) -> float | None:
    """The least length of visiting the stages in order, trying every combination of their poses, over
    geometry.distance_table's legs; None when no combination is connected."""
    obstacles = [r for _, r in world.inflated_obstacles()]
    start = tuple(map(float, world.robot.start))
    table = distance_table([start, *(p for s in stages for p in s)], world.workspace, obstacles)
    best = math.inf
    for choice in itertools.product(*stages):
        route = [start, *choice]
        if all(a in table and b in table[a] for a, b in zip(route, route[1:])):
            best = min(best, sum(table[a][b] for a, b in zip(route, route[1:])))
    return None if best == math.inf else best


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    objects=st.lists(points, min_size=2, max_size=4, unique=True),
    targets=st.lists(points, min_size=4, max_size=4, unique=True),
    goals=st.lists(points, max_size=2, unique=True),
    obstacles=st.lists(st.tuples(cells, cells, st.sampled_from([500, 1000]), st.sampled_from([500, 2000])), max_size=3),
    data=st.data(),
)
def test_the_chain_bound_is_the_cheapest_visit_of_its_poses(objects, targets, goals, obstacles, data) -> None:
    # 2 to 4 objects in a fixed order, go-tos between them, home at the end; a movable object's later pick-up
    # is not known (it may have been moved before), so the bound skips it
    movable = data.draw(st.sets(st.integers(1, len(objects)), max_size=1), label="movable")
    world = _world(objects, targets, goals[: 4 - len(objects)], obstacles, movable)
    tasks: list[str] = []
    for j in range(1, len(objects) + 1):
        tasks += [f"PickUp[{j}]", f"DropOff[{j}, t{j}]"]
    for g in range(1, len(world.locations) - len(targets) + 1):
        tasks.insert(data.draw(st.integers(1, len(tasks)), label=f"go-to {g}"), f"GoTo(g{g})")
    formula = parse_formula(" U ".join([*tasks, "GoHome"]))
    expected = []
    for n, task in enumerate([*tasks, "GoHome"]):
        if task.startswith("PickUp"):
            j = int(task[7:-1])
            if n == 0 or j not in movable:  # each object at its start: the chain picks it up once
                expected.append([p for _, p in world.poses_in_front(j, world.object(j).position)])
        elif task.startswith("DropOff"):
            j = int(task[8])
            expected.append([p for _, p in world.poses_in_front(j, world.locations[f"t{j}"])])
        elif task.startswith("GoTo"):
            expected.append([world.locations[task[5:-1]]])
        else:
            expected.append([world.robot.home_point])
    stages = chain_stages(formula, world)
    assert [s.points for s in stages] == expected
    bound = stages_cost(stages, world)
    assert bound == pytest.approx(_every_pose_choice(world, expected))
    event(f"{len(objects)} objects, {len(movable)} movable")
    if bound is not None and not movable:
        prior = compute_prior(ast.Mission(formula), world, (Objective.MANHATTAN,), "tight")
        assert prior.bound == pytest.approx(bound)
        assert prior.first is not None and manhattan_length(prior.first) == pytest.approx(bound)  # the same legs


def test_a_later_pick_up_is_placed_only_when_the_chain_accounts_for_every_pick_up() -> None:
    world = _world([(3000, 3000)], [(6000, 6000), (8000, 2000)], [], [], set())
    twice = "PickUp[1] U DropOff[1, t1] U PickUp[1] U DropOff[1, t2]"
    stages = chain_stages(parse_formula(twice), world)
    assert [s.task for s in stages][2] == ast.PickUp(1)
    assert stages[2].points == [p for _, p in world.poses_in_front(1, world.locations["t1"])]  # where the chain left it
    # another PickUp[1] elsewhere: the object may be picked up three times, so the second pick-up is not known
    stages = chain_stages(parse_formula(f"({twice}) & G (PickUp[1] -> x >= 0)"), world)
    assert ast.PickUp(1) not in [s.task for s in stages[1:]]
    # a drop-off without a target leaves the object somewhere unknown
    stages = chain_stages(parse_formula("PickUp[1] U DropOff[1] U GoTo(t2) U PickUp[1] U DropOff[1, t1]"), world)
    assert [s.task for s in stages] == [ast.PickUp(1), ast.GoTo("t2"), ast.DropOff(1, "t1")]
    # movable: whatever the limits say, another pick-up may have moved it
    movable = _world([(3000, 3000)], [(6000, 6000), (8000, 2000)], [], [], {1})
    assert ast.PickUp(1) not in [s.task for s in chain_stages(parse_formula(twice), movable)[1:]]


def test_two_objects_is_proven_optimal_without_a_solver() -> None:
    folder = ROOT / "specs" / "two-objects"
    plan = Planner(load_formula(folder / "mission.ltl"), load_world(folder / "world.yaml"), Request()).plan()
    assert plan.verified and plan.optimality == "global" and not plan.solver_used
    assert plan.objective_value == pytest.approx(plan.bound) == pytest.approx(35600)


def test_six_boxes_in_order_are_proven_optimal_without_a_solver() -> None:
    world = World.model_validate(warehouse(6))
    plan = Planner(ast.Mission(parse_formula(in_order(6))), world, Request()).plan()
    assert plan.verified and plan.optimality == "global" and not plan.solver_used
    assert plan.objective_value == pytest.approx(plan.bound)
    assert [task for _, task in plan.tasks][-1] == "GoHome"
