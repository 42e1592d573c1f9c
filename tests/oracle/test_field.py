"""The Hanan grid's windows as arrays (``field.py``) against the A* (``hanan.py``, ``steps.py``): on random
worlds every answer the geometry gives — chain costs, distance tables, distances to a box, the fewest-step
chain of the first plan with its points — is the same either way; windows that start too small grow until
they hold the shortest paths; and at map scale the first plan and the bounds do not change.
"""

from __future__ import annotations

import contextlib
import random
from collections.abc import Iterator

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from itmp_cli.bench import realmap
from itmp_cli.oracle import field, hanan, plane
from itmp_cli.oracle.bounds import chain_stages, reach_bound, stages_cost
from itmp_cli.oracle.firstplan import geometric_plan
from itmp_cli.oracle.geometry import (
    chain_cost,
    distance_table,
    fewest_step_chain,
    free,
    manhattan_distance_to_box,
    manhattan_shortest_path,
)
from itmp_cli.oracle.hanan import HananGrid
from itmp_cli.oracle.tours import best_tour, unordered_visits
from itmp_cli.spec import ast, parse_formula
from itmp_cli.world import Interval, Rect, World

SIZE = 40
WORKSPACE = Rect(x=Interval(lo=0, hi=SIZE), y=Interval(lo=0, hi=SIZE))


def box(x_lo: float, x_hi: float, y_lo: float, y_hi: float) -> Rect:
    return Rect(x=Interval(lo=x_lo, hi=x_hi), y=Interval(lo=y_lo, hi=y_hi))


@contextlib.contextmanager
def searched_by(how: str, first_margin: float | None = None) -> Iterator[None]:
    """Every search of the block by the A* (``"astar"``) or over arrays (``"arrays"``), whatever the size;
    ``first_margin`` makes the first windows smaller, so that they must grow."""
    saved = hanan.ARRAYS_FROM, hanan.ARRAYS_LOADED_FROM, field.FIRST_MARGIN, plane.VECTORISED_FROM
    everything = 0 if how == "arrays" else 1 << 60
    hanan.ARRAYS_FROM = hanan.ARRAYS_LOADED_FROM = plane.VECTORISED_FROM = everything
    if first_margin is not None:
        field.FIRST_MARGIN = first_margin
    try:
        yield
    finally:
        hanan.ARRAYS_FROM, hanan.ARRAYS_LOADED_FROM, field.FIRST_MARGIN, plane.VECTORISED_FROM = saved


def both(compute, first_margin: float | None = None):
    with searched_by("astar"):
        expected = compute()
    with searched_by("arrays", first_margin):
        found = compute()
    return expected, found


@st.composite
def worlds(draw: st.DrawFn) -> tuple[list[Rect], list[tuple[float, float]]]:
    """0-10 rectangles (some sticking out of the workspace, some touching) and a few free points, some
    of them on half units so that they add grid lines of their own."""
    obstacles = []
    for _ in range(draw(st.integers(0, 10))):
        x, y = draw(st.integers(-4, SIZE - 2)), draw(st.integers(-4, SIZE - 2))
        obstacles.append(box(x, x + draw(st.integers(1, 16)), y, y + draw(st.integers(1, 16))))
    coordinate = st.integers(0, 2 * SIZE).map(lambda v: v / 2)
    points = draw(st.lists(st.tuples(coordinate, coordinate), min_size=2, max_size=7, unique=True))
    points = [p for p in points if free(p, WORKSPACE, obstacles)]
    assume(len(points) >= 2)
    return obstacles, points


same_answers = settings(max_examples=80, derandomize=True, deadline=None, suppress_health_check=list(HealthCheck))


@same_answers
@given(worlds(), st.sampled_from([None, 1e-6]))
def test_chain_costs_are_the_a_stars(world, first_margin) -> None:
    obstacles, points = world
    start, rest = points[0], points[1:]
    stages = [rest[i : i + 2] for i in range(0, len(rest), 2)]
    expected, found = both(lambda: chain_cost(start, stages, WORKSPACE, obstacles), first_margin)
    assert found == expected


@same_answers
@given(worlds(), st.sampled_from([None, 1e-6]))
def test_distance_tables_are_the_a_stars(world, first_margin) -> None:
    obstacles, points = world
    if obstacles:  # a point inside an obstacle is left out of the table
        points.append(((obstacles[0].x.lo + obstacles[0].x.hi) / 2, (obstacles[0].y.lo + obstacles[0].y.hi) / 2))
    expected, found = both(lambda: distance_table(points, WORKSPACE, obstacles), first_margin)
    assert found == expected


@same_answers
@given(worlds(), st.integers(0, 12), st.integers(0, 12), st.sampled_from([None, 1e-6]))
def test_distances_to_a_box_are_the_a_stars(world, width: int, height: int, first_margin) -> None:
    obstacles, points = world
    (x, y), start = points[1], points[0]
    region = (x, min(x + width, SIZE), y, min(y + height, SIZE))
    expected, found = both(lambda: manhattan_distance_to_box(start, region, WORKSPACE, obstacles), first_margin)
    assert found == expected


@same_answers
@given(worlds(), st.sampled_from([None, 1e-6]))
def test_the_fewest_step_chain_is_the_a_stars_to_the_point(world, first_margin) -> None:
    """Cost, steps, choices and every point of every leg: the first plan is built from these."""
    obstacles, points = world
    start, rest = points[0], points[1:]
    stages = [rest[i : i + 3] for i in range(0, len(rest), 3)]
    after = [s % 2 for s in range(len(stages))]

    def in_place(s: int, previous: int | None, index: int) -> int:
        return 1 + (previous is not None and (previous + index + s) % 2 == 1)

    expected, found = both(lambda: fewest_step_chain(start, stages, WORKSPACE, obstacles, after, in_place), first_margin)
    assert found == expected


def test_a_window_grows_until_it_holds_the_detour() -> None:
    """A wall between the ends, open only far above them: the path leaves the ends' box by 30, so the
    first window (the box and a small margin) cannot prove it and larger ones are built."""
    wall = [box(19, 21, -5, 35)]
    start, goal = (10.0, 5.0), (30.0, 5.0)
    grid = HananGrid([start, goal], WORKSPACE, wall)
    with searched_by("arrays", first_margin=0.01):
        fields = field.Fields(grid)
        found = fields.settle({grid.cell(start): 0.0}, [grid.cell(goal)], strict=True)
        assert found.at(*grid.cell(goal)) == 20.0 + 2 * 30.0
        assert len(fields._windows) > 1
        assert manhattan_shortest_path(start, goal, WORKSPACE, wall).length == 80.0


def test_a_window_too_large_leaves_the_search_to_the_a_star(monkeypatch) -> None:
    obstacles = [box(5, 6, 0, 30), box(12, 13, 10, 40), box(20, 21, 0, 30)]
    points = [(1.0, 1.0), (30.0, 2.0), (15.0, 35.0)]
    with searched_by("astar"):
        expected = distance_table(points, WORKSPACE, obstacles), chain_cost(points[0], [points[1:]], WORKSPACE, obstacles)
    monkeypatch.setattr(field, "MAX_WINDOW", 4)
    grid = HananGrid(points, WORKSPACE, obstacles)
    with pytest.raises(field.WindowTooLarge):
        field.Fields(grid).settle({grid.cell(points[0]): 0.0}, [grid.cell(points[1])])
    with searched_by("arrays"):
        assert (
            distance_table(points, WORKSPACE, obstacles),
            chain_cost(points[0], [points[1:]], WORKSPACE, obstacles),
        ) == expected


@settings(max_examples=60, derandomize=True, deadline=None)
@given(st.lists(st.tuples(st.integers(-5, 45), st.integers(-5, 45)), max_size=30), st.integers(0, 10**6))
def test_free_points_tested_together_are_free_one_by_one(points, seed: int) -> None:
    rng = random.Random(seed)
    obstacles = [
        box(x, x + rng.randint(1, 9), y, y + rng.randint(1, 9))
        for x, y in ((rng.randint(-3, 38), rng.randint(-3, 38)) for _ in range(12))
    ]
    one_by_one = [p for p in points if free(p, WORKSPACE, obstacles)]
    with searched_by("arrays"):
        assert plane.free_points(points, WORKSPACE, obstacles) == one_by_one


# --------------------------------------------------------------------------- at map scale


def _geometry(size: int) -> dict:
    made = realmap.realmap(size)
    world = World.model_validate(made["world"])
    mission = ast.Mission(parse_formula(made["mission"]))
    found = geometric_plan(mission, world)
    answers = {
        "first": None if found is None else ([w.to_json() for w in found[0]], found[1]),
        "chain": stages_cost(chain_stages(mission.formula, world), world),
        "reach": reach_bound(mission.formula, world),
    }
    visits = unordered_visits(mission.formula, world)
    if visits is not None:
        answers["tours"] = [best_tour(visits, world, one_object) for one_object in (False, True)]
    return answers


@pytest.mark.parametrize("size", [151, 154])
def test_on_a_floor_plan_the_first_plan_and_the_bounds_are_the_a_stars(size: int) -> None:
    expected, found = both(lambda: _geometry(size))
    assert found == expected


def test_the_distance_field_is_the_a_stars_on_every_node_of_a_floor_plan() -> None:
    """Node by node, over a whole window: the arrays' Dijkstra against the A*'s labels from one source."""
    world = World.model_validate(realmap.realmap(150)["world"])
    obstacles = [r for _, r in world.inflated_obstacles()]
    start = world.robot.start
    grid = HananGrid([start], world.workspace, obstacles)
    rng = random.Random(5)
    targets = [
        (grid.xs[i], grid.ys[j]) for i, j in ((rng.randrange(len(grid.xs)), rng.randrange(len(grid.ys))) for _ in range(40))
    ]
    targets = [t for t in dict.fromkeys(targets) if free(t, world.workspace, obstacles)]
    with searched_by("arrays"):
        settled = field.Fields(grid).settle({grid.cell(start): 0.0}, [grid.cell(t) for t in targets])
    by_a_star = grid.search({start: 0.0}, targets, guided=False)
    for t in targets:
        assert settled.at(*grid.cell(t)) == (by_a_star[t][0] if t in by_a_star else float("inf"))
    assert any(t in by_a_star for t in targets)
