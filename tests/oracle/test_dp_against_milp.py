"""The geometry's dynamic programming against the MILP (issue 24): on random small worlds with 2 to 4
objects, in a fixed order and in any order, the value the geometry proves global with no solver is the
MILP's optimum at the plan's horizon, solved with no geometry at all (the slides' formulation: no first
plan, no bound cut). Both directions fail: a DP value below the MILP's optimum would be a bound that is
not reached, above it a plan the DP missed (or a bound that is not valid)."""

from __future__ import annotations

import random

import pytest
from pydantic import ValidationError

from itmp_cli.oracle.geometry import free
from itmp_cli.planning.planner import Planner
from itmp_cli.planning.request import Request
from itmp_cli.spec import ast, parse_formula
from itmp_cli.world import World

SIDE = 6000


def _random_world(rng: random.Random, objects: int) -> World | None:
    """A world of one to three walls, ``objects`` objects each with a target, random approach headings; None when
    the draw put a pose inside a wall (the caller draws again)."""
    walls = []
    for _ in range(rng.randint(1, 3)):
        x, y = rng.randrange(1000, 4500, 100), rng.randrange(1000, 4500, 100)
        w, h = (rng.randrange(200, 500, 100), rng.randrange(1000, 2500, 100))[:: rng.choice((1, -1))]
        walls.append({"x": [x, x + w], "y": [y, y + h]})
    points = rng.sample([(x, y) for x in range(500, SIDE, 1000) for y in range(500, SIDE, 1000)], 2 * objects + 1)
    try:
        world = World.model_validate(
            {
                "workspace": {"x": [0, SIDE], "y": [0, SIDE]},
                "robot": {"start": list(points[0]), "size": 400},
                "objects": [
                    {
                        "id": j + 1,
                        "position": list(points[1 + j]),
                        "approach": sorted(rng.sample([0, 90, 180, 270], rng.randint(1, 4))),
                    }
                    for j in range(objects)
                ],
                "obstacles": walls,
                "locations": {f"t{j + 1}": list(points[1 + objects + j]) for j in range(objects)},
            }
        )
    except ValidationError:
        return None
    obstacles = [r for _, r in world.inflated_obstacles()]
    poses = [p for o in world.objects for _, p in world.poses_in_front(o.id, o.position)]
    poses += [p for o in world.objects for _, p in world.poses_in_front(o.id, world.locations[f"t{o.id}"])]
    return world if all(free(p, world.workspace, obstacles) for p in poses) else None


def _in_order(objects: int) -> str:
    return " U ".join([*(f"PickUp[{j}] U DropOff[{j}, t{j}]" for j in range(1, objects + 1)), "GoHome"])


def _any_order(objects: int) -> str:
    return " & ".join([*(f"F (PickUp[{j}] & F DropOff[{j}, t{j}])" for j in range(1, objects + 1)), "F GoHome"])


CASES = [(seed, n, "in order") for seed, n in ((1, 2), (2, 2), (3, 3), (4, 3), (5, 4))] + [
    (seed, n, "any order") for seed, n in ((6, 2), (7, 2), (8, 3), (9, 3), (10, 4))
]


@pytest.mark.parametrize(("seed", "objects", "order"), CASES, ids=[f"{o.replace(' ', '-')}-{n}-seed{s}" for s, n, o in CASES])
def test_the_geometry_proves_the_milp_optimum(seed: int, objects: int, order: str) -> None:
    rng = random.Random(seed)
    world = None
    while world is None:
        world = _random_world(rng, objects)
    mission = ast.Mission(parse_formula(_in_order(objects) if order == "in order" else _any_order(objects)))
    proven = Planner(mission, world, Request()).plan()
    assert proven.verified and proven.status == "optimal" and proven.optimality == "global"
    assert proven.solver == "none"  # settled by the geometry alone
    solved = Planner(mission, world, Request(horizon=proven.horizon, formulation="slides", solver="cpsat", time_limit=120)).plan()
    assert solved.verified and solved.status == "optimal" and solved.solver == "cpsat"
    assert solved.objective_value == pytest.approx(proven.objective_value)
