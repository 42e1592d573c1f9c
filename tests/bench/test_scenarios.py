"""Scenario families: valid worlds, parseable missions, fixed seeds, files that round-trip, solvable small sizes."""

from __future__ import annotations

import random

import pytest
import yaml
from conftest import SEED_SPEC, SEED_WORLD

from itmp_cli.bench import scenarios
from itmp_cli.binding import check_references
from itmp_cli.errors import InputError
from itmp_cli.oracle.geometry import free, manhattan_shortest_path
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import ast, load_formula, parse_formula
from itmp_cli.world import World, load_world

SIZES = {
    "seed": [1],
    "passages": [1, 4, 13],
    "maze": [2, 3, 6],
    "clutter": [0, 10, 160],
    "pickdrop": [1, 3, 5],
    "pickdrop-any": [2, 3],
    "fleet": [11, 22, 36],
    "polygons": [13, 16, 39],
    "realmap": [150, 501, 1004],
}
INSTANCES = [(family, size) for family, sizes in SIZES.items() for size in sizes]


def _world(scenario: scenarios.Scenario) -> World:
    return World.model_validate(scenario.world)


def _obstacles(world: World):
    return [rect for _, rect in world.inflated_obstacles()]


def test_every_family_is_covered() -> None:
    assert set(SIZES) == set(scenarios.FAMILIES)


def test_seed_equals_the_files_in_specs() -> None:
    assert scenarios.SEED_MISSION == SEED_SPEC.read_text(encoding="utf-8")
    assert scenarios.SEED_WORLD == yaml.safe_load(SEED_WORLD.read_text(encoding="utf-8"))


@pytest.mark.parametrize("family, size", INSTANCES)
def test_instance_is_a_valid_world_and_mission(family: str, size: int) -> None:
    scenario = scenarios.FAMILIES[family](size)
    assert (scenario.family, scenario.size) == (family, 1 if family == "seed" else size)
    world = _world(scenario)
    mission = ast.Mission(parse_formula(scenario.mission), f"{scenario.name}.ltl")
    check_references(mission, world, scenario.mission)


@pytest.mark.parametrize("family, size", INSTANCES)
def test_instances_are_deterministic(family: str, size: int) -> None:
    assert scenarios.FAMILIES[family](size) == scenarios.FAMILIES[family](size)


@pytest.mark.parametrize("family, size", [("maze", 3), ("clutter", 10), ("pickdrop", 2)])
def test_written_files_round_trip(tmp_path, family: str, size: int) -> None:
    scenario = scenarios.FAMILIES[family](size)
    spec_path, world_path = scenarios.write(scenario, tmp_path / "out")
    assert (spec_path.name, world_path.name) == (f"{scenario.name}.ltl", f"{scenario.name}.yaml")
    assert load_world(world_path) == _world(scenario)
    assert load_formula(spec_path).formula == parse_formula(scenario.mission)


@pytest.mark.parametrize("side", [2, 3, 4, 6])
def test_maze_is_perfect_and_every_cell_is_reachable(side: int) -> None:
    carved = scenarios._carve(side, random.Random(scenarios.SEED + side))
    passages = {frozenset((cell, other)) for cell, others in carved.items() for other in others}
    assert len(carved) == side * side and len(passages) == side * side - 1  # connected with n - 1 edges: a tree
    world = _world(scenarios.maze(side))
    centre = scenarios.CELL / 2
    cells = [(i * scenarios.CELL + centre, j * scenarios.CELL + centre) for i in range(side) for j in range(side)]
    for cell in cells:
        assert manhattan_shortest_path(world.robot.start, cell, world.workspace, _obstacles(world)) is not None, cell


def test_maze_walls_are_merged_along_their_lines() -> None:
    world = _world(scenarios.maze(6))
    assert any(max(o.x.hi - o.x.lo, o.y.hi - o.y.lo) > 2 * scenarios.CELL for o in world.obstacles)


@pytest.mark.parametrize("family, size", [("passages", 1), ("passages", 6), ("passages", 13), ("clutter", 40), ("clutter", 160)])
def test_goal_is_reachable(family: str, size: int) -> None:
    world = _world(scenarios.FAMILIES[family](size))
    goal = world.locations["goal"]
    assert free(goal, world.workspace, _obstacles(world))
    assert manhattan_shortest_path(world.robot.start, goal, world.workspace, _obstacles(world)) is not None


@pytest.mark.parametrize("objects", [1, 5])
def test_pickdrop_poses_are_free(objects: int) -> None:
    world = _world(scenarios.pickdrop(objects))
    places = [o.position for o in world.objects] + [world.locations[f"t{j}"] for j in range(1, objects + 1)]
    ids = [o.id for o in world.objects] * 2
    for obj, place in zip(ids, places):
        for _, pose in world.poses_in_front(obj, place):
            assert free(pose, world.workspace, _obstacles(world)), (obj, place, pose)


@pytest.mark.parametrize(
    "family, size", [("passages", 0), ("passages", 14), ("maze", 1), ("pickdrop", 0), ("polygons", 10), ("polygons", 41)]
)
def test_sizes_a_family_cannot_make_are_input_errors(family: str, size: int) -> None:
    with pytest.raises(InputError):
        scenarios.generate(family, size)


@pytest.mark.parametrize("family, size", [("passages", 1), ("maze", 2), ("clutter", 5), ("pickdrop", 1)])
def test_small_instances_plan_with_cbc(family: str, size: int) -> None:
    scenario = scenarios.FAMILIES[family](size)
    plan = Planner(ast.Mission(parse_formula(scenario.mission)), _world(scenario), Request(solver="cbc", time_limit=30)).plan()
    assert plan.verified and plan.status == "optimal"


@pytest.mark.parametrize("size", [13, 26, 39])
def test_polygons_are_slanted_and_every_point_is_free_and_reachable(size: int) -> None:
    scenario = scenarios.polygons(size)
    world = _world(scenario)
    count, visits = divmod(size, 10)
    grown = [polygon for _, polygon in world.inflated_polygons()]
    assert len(grown) == count and all(not polygon.axis_aligned for polygon in grown)
    assert scenario.mission == " & ".join(f"F GoTo(p{i})" for i in range(1, visits + 1)) + "\n"
    shapes = _obstacles(world) + grown
    for i in range(1, visits + 1):
        point = world.locations[f"p{i}"]
        assert free(point, world.workspace, shapes), point
        assert manhattan_shortest_path(world.robot.start, point, world.workspace, shapes) is not None, point


def test_a_small_polygon_instance_plans_and_is_checked() -> None:
    scenario = scenarios.polygons(13)
    request = Request(always_solve=True, time_limit=30)
    plan = Planner(ast.Mission(parse_formula(scenario.mission)), _world(scenario), request).plan()
    assert plan.verified and plan.status == "optimal" and plan.solver == "z3"
