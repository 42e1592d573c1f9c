"""Fewest steps among the shortest paths (``steps.fewest_steps``, ``fewest_step_chain``).

Checked against a brute force that knows nothing of the Hanan grid: on integer worlds, every point of
the unit grid may end a step, a step is any pair of points whose segment keeps the side rule of every
obstacle, and the distance is a breadth-first search over unit edges. The unit grid refines the Hanan
grid, so agreement also checks that step ends may be taken on the Hanan grid without losing a step.
"""

from __future__ import annotations

import itertools
from collections import deque

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from itmp_cli.model.siderule import side_rule_holds
from itmp_cli.oracle.geometry import Pt, fewest_step_chain, manhattan_shortest_path
from itmp_cli.oracle.hanan import HananGrid
from itmp_cli.oracle.steps import fewest_steps
from itmp_cli.world import Interval, Rect

SIZE = 12
WORKSPACE = Rect(x=Interval(lo=0, hi=SIZE), y=Interval(lo=0, hi=SIZE))


def box(x_lo: float, x_hi: float, y_lo: float, y_hi: float) -> Rect:
    return Rect(x=Interval(lo=x_lo, hi=x_hi), y=Interval(lo=y_lo, hi=y_hi))


def _unit_distances(start: tuple[int, int], obstacles: list[Rect]) -> dict[tuple[int, int], int]:
    distance = {start: 0}
    queue = deque([start])
    while queue:
        here = queue.popleft()
        for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            there = (here[0] + dx, here[1] + dy)
            mid = ((here[0] + there[0]) / 2, (here[1] + there[1]) / 2)
            if there not in distance and WORKSPACE.contains(there) and not any(o.strictly_contains(mid) for o in obstacles):
                distance[there] = distance[here] + 1
                queue.append(there)
    return distance


def brute_leg(start: tuple[int, int], goal: tuple[int, int], obstacles: list[Rect]) -> tuple[int, int] | None:
    """(length, fewest steps) from start to goal over unit-grid step ends, or None if unreachable."""
    distance = _unit_distances(start, obstacles)
    if goal not in distance:
        return None
    steps = {start: 0}
    queue = deque([start])
    while queue:
        p = queue.popleft()
        if p == goal:
            return distance[goal], steps[p]
        for q, d in distance.items():
            tight = d == distance[p] + abs(p[0] - q[0]) + abs(p[1] - q[1])
            if q not in steps and tight and all(side_rule_holds(p, q, o) for o in obstacles):
                steps[q] = steps[p] + 1
                queue.append(q)
    raise AssertionError("the goal has a distance, so some shortest path of steps reaches it")


def assert_steps_realise(points: list[Pt], start: Pt, goal: Pt, length: float, steps: int, obstacles: list[Rect]) -> None:
    assert points[0] == start and points[-1] == goal and len(points) - 1 == steps
    assert sum(abs(a[0] - b[0]) + abs(a[1] - b[1]) for a, b in zip(points, points[1:])) == pytest.approx(length)
    for a, b in zip(points, points[1:]):
        assert all(side_rule_holds(a, b, o) for o in obstacles), f"step {a} -> {b} breaks the side rule"


@st.composite
def small_worlds(draw) -> tuple[list[Rect], tuple[int, int], tuple[int, int]]:
    obstacles = []
    for _ in range(draw(st.integers(0, 6))):
        x, y = draw(st.integers(-1, SIZE - 2)), draw(st.integers(-1, SIZE - 2))
        obstacles.append(box(x, x + draw(st.integers(1, 6)), y, y + draw(st.integers(1, 6))))
    free = [p for p in itertools.product(range(SIZE + 1), repeat=2) if not any(o.strictly_contains(p) for o in obstacles)]
    assume(len(free) >= 2)
    start, goal = draw(st.sampled_from(free)), draw(st.sampled_from(free))
    assume(start != goal)
    return obstacles, start, goal


# --------------------------------------------------------------------------- hand-checked


def test_fewest_bends_cut_greedily_is_not_fewest_steps() -> None:
    # The shortest path with the fewest bends runs (4,0) -> (10,0) -> (10,7) -> (11,7), and neither
    # (4,0) -> (10,7) nor (10,0) -> (11,7) keeps the side rule: three steps. Over (5,5) it takes two.
    obstacles = [box(10, 16, 0, 3), box(5, 10, 11, 16), box(12, 16, 0, 5), box(1, 5, 5, 6)]
    workspace = box(0, 20, 0, 20)
    bends = manhattan_shortest_path((4, 0), (11, 7), workspace, obstacles)
    assert bends is not None and bends.points == ((4, 0), (10, 0), (10, 7), (11, 7))
    found = fewest_steps(HananGrid([(4.0, 0.0), (11.0, 7.0)], workspace, obstacles), {(4.0, 0.0): (0.0, 0)}, [(11.0, 7.0)])
    length, steps, points = found[(11.0, 7.0)]
    assert (length, steps) == (14.0, 2)
    assert_steps_realise(points, (4.0, 0.0), (11.0, 7.0), 14.0, 2, obstacles)


def test_an_open_room_is_one_step_and_a_wall_costs_two() -> None:
    grid = HananGrid([(1.0, 1.0), (9.0, 8.0)], WORKSPACE, [])
    assert fewest_steps(grid, {(1.0, 1.0): (0.0, 0)}, [(9.0, 8.0)])[(9.0, 8.0)][:2] == (15.0, 1)
    wall = [box(4, 6, -1, 10)]  # from below the floor up to y = 10
    found = fewest_steps(HananGrid([(1.0, 1.0), (9.0, 1.0)], WORKSPACE, wall), {(1.0, 1.0): (0.0, 0)}, [(9.0, 1.0)])
    length, steps, points = found[(9.0, 1.0)]
    assert (length, steps) == (8.0 + 2 * 9.0, 3)  # up to y = 10, across, down: no box of two steps clears the wall
    assert_steps_realise(points, (1.0, 1.0), (9.0, 1.0), length, steps, wall)


def test_sources_carry_their_cost_and_steps() -> None:
    # Two sources at equal cost to the target: the one with fewer steps so far wins; a cheaper one
    # with more steps wins over both, since cost comes first.
    grid = HananGrid([(0.0, 0.0), (0.0, 10.0), (5.0, 5.0), (10.0, 10.0)], box(0, 10, 0, 10), [])
    target = [(10.0, 10.0)]
    found = fewest_steps(grid, {(0.0, 0.0): (0.0, 4), (0.0, 10.0): (10.0, 1)}, target)
    assert found[(10.0, 10.0)][:2] == (20.0, 2) and found[(10.0, 10.0)][2][0] == (0.0, 10.0)
    found = fewest_steps(grid, {(0.0, 0.0): (0.0, 4), (0.0, 10.0): (10.0, 1), (5.0, 5.0): (9.0, 7)}, target)
    assert found[(10.0, 10.0)][:2] == (19.0, 8)


def test_unreachable_and_enclosed_targets_are_left_out() -> None:
    ring = [box(2, 8, 2, 3), box(2, 8, 7, 8), box(2, 3, 2, 8), box(7, 8, 2, 8)]
    grid = HananGrid([(0.0, 0.0), (5.0, 5.0)], WORKSPACE, ring)
    assert fewest_steps(grid, {(0.0, 0.0): (0.0, 0)}, [(5.0, 5.0)]) == {}
    assert fewest_step_chain((0, 0), [[(5, 5)]], WORKSPACE, ring, [0], lambda *_: 1) is None


# --------------------------------------------------------------------------- properties


@settings(max_examples=60, derandomize=True, deadline=None, suppress_health_check=list(HealthCheck))
@given(small_worlds())
def test_fewest_steps_equal_the_unit_grid_brute_force(world: tuple[list[Rect], tuple[int, int], tuple[int, int]]) -> None:
    obstacles, start, goal = world
    expected = brute_leg(start, goal, obstacles)
    s, g = (float(start[0]), float(start[1])), (float(goal[0]), float(goal[1]))
    found = fewest_steps(HananGrid([s, g], WORKSPACE, obstacles), {s: (0.0, 0)}, [g])
    if expected is None:
        assert found == {}
        return
    length, steps, points = found[g]
    assert (length, steps) == expected
    assert_steps_realise(points, s, g, length, steps, obstacles)


@settings(max_examples=30, derandomize=True, deadline=None, suppress_health_check=list(HealthCheck))
@given(
    small_worlds(),
    st.lists(st.lists(st.tuples(st.integers(0, SIZE), st.integers(0, SIZE)), min_size=1, max_size=3), min_size=1, max_size=3),
)
def test_the_chain_is_cheapest_then_fewest_steps(world, stages) -> None:
    """Against every choice of one candidate per stage, each leg by the brute force; a leg of no length
    costs ``in_place`` steps, any other its steps plus ``after``."""
    obstacles, start, _ = world
    free = lambda p: not any(o.strictly_contains(p) for o in obstacles)  # noqa: E731
    stages = [[p for p in stage if free(p)] for stage in stages]
    assume(all(stages))
    after = [s % 2 for s in range(len(stages))]

    def in_place(s: int, previous: int | None, index: int) -> int:
        return 1 + (previous is not None and (previous + index + s) % 2 == 1)

    best = None
    for choice in itertools.product(*(range(len(stage)) for stage in stages)):
        here, previous, total = start, None, (0, 0)
        for s, index in enumerate(choice):
            there = stages[s][index]
            if there == here:
                leg = (0, in_place(s, previous, index))
            else:
                found = brute_leg(here, there, obstacles)
                if found is None:
                    break
                leg = (found[0], found[1] + after[s])
            total = (total[0] + leg[0], total[1] + leg[1])
            here, previous = there, index
        else:
            best = total if best is None else min(best, total)
    chain = fewest_step_chain(start, stages, WORKSPACE, obstacles, after, in_place)
    if best is None:
        assert chain is None
        return
    assert chain is not None and (chain.cost, chain.steps) == best
    here, steps, previous = (float(start[0]), float(start[1])), 0, None
    for s, (index, leg) in enumerate(zip(chain.choices, chain.legs)):
        there = (float(stages[s][index][0]), float(stages[s][index][1]))
        assert leg[0] == here and leg[-1] == there
        steps += in_place(s, previous, index) if len(leg) == 1 else len(leg) - 1 + after[s]
        for a, b in zip(leg, leg[1:]):
            assert all(side_rule_holds(a, b, o) for o in obstacles)
        here, previous = there, index
    assert steps == chain.steps
