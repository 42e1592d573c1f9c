"""Polygon obstacles in world files: convex ones in either orientation, non-convex and degenerate ones
refused at the vertex concerned (world/shapes.py)."""

from __future__ import annotations

import pytest
from conftest import run_itmp

from itmp_cli.errors import WorldError
from itmp_cli.world import parse_world

HEAD = "workspace: {x: [0, 10], y: [0, 10]}\nrobot: {start: [1, 1], size: 1}\nobstacles:\n"


def _world(polygon: str):
    return parse_world(HEAD + f"  - {{name: p, polygon: {polygon}}}\n  - {{x: [8, 9], y: [1, 2]}}\n", "w.yaml")


def _error(polygon: str) -> WorldError:
    with pytest.raises(WorldError) as info:
        _world(polygon)
    return info.value


@pytest.mark.parametrize("polygon", ["[[5, 5], [8, 5], [8, 8]]", "[[8, 8], [8, 5], [5, 5]]"])
def test_a_convex_polygon_is_kept_counter_clockwise_in_either_orientation(polygon: str) -> None:
    world = _world(polygon)
    vertices = world.obstacles[0].polygon
    assert set(vertices) == {(5.0, 5.0), (8.0, 5.0), (8.0, 8.0)}
    signed = sum(a[0] * b[1] - a[1] * b[0] for a, b in zip(vertices, vertices[1:] + vertices[:1]))
    assert signed > 0
    assert world.obstacle_keys() == ["p", "obstacle 2"]
    assert [k for k, _ in world.inflated_obstacles()] == ["obstacle 2"]  # rectangles stay rectangles
    assert [k for k, _ in world.polygons()] == ["p"]


def test_repeats_and_vertices_on_a_straight_run_are_dropped() -> None:
    vertices = _world("[[3, 3], [4, 3], [5, 3], [5, 5], [5, 5], [3, 3]]").obstacles[0].polygon
    assert vertices == ((3.0, 3.0), (5.0, 3.0), (5.0, 5.0))


def test_the_inflated_polygon_is_the_minkowski_sum_with_the_footprint() -> None:
    """A triangle grown by the square of half-side 0.5: its edges pushed out by 0.5 (|nx| + |ny|), plus
    the axis-aligned sides where the normal turns through an axis."""
    ((_, grown),) = _world("[[5, 5], [8, 5], [8, 8]]").inflated_polygons()
    assert grown.vertices == ((4.5, 4.5), (8.5, 4.5), (8.5, 8.5), (7.5, 8.5), (4.5, 5.5))
    assert grown.edges == ((0, -1, -4.5), (1, 0, 8.5), (0, 1, 8.5), (-1, 1, 1.0), (-1, 0, -4.5))


def test_a_non_convex_polygon_is_refused_at_the_vertex_that_turns_the_wrong_way() -> None:
    error = _error("[[3, 3], [6, 3], [6, 6], [5, 4], [3, 6]]")
    assert "turns the wrong way at vertex 4 (5, 4)" in error.message and "split it into convex pieces" in error.message
    assert (error.location.line, error.location.column) == (4, 49)  # at [5, 4]


def test_a_self_intersecting_polygon_is_refused() -> None:
    error = _error("[[5, 2], [8, 8], [2, 5], [8, 3], [3, 8]]")  # a pentagram: every turn to the left, twice round
    assert "crosses itself" in error.message and "vertex 3" in error.message


@pytest.mark.parametrize("polygon", ["[[3, 3], [6, 3]]", "[[0, 0], [1, 1], [2, 2]]", "[[1, 1], [1, 1], [1, 1]]"])
def test_a_degenerate_polygon_is_refused(polygon: str) -> None:
    assert "at least 3 vertices that are not all on one line" in _error(polygon).message


def test_a_start_inside_the_inflated_polygon_is_refused() -> None:
    error = _error("[[0.5, 0.5], [3, 0.5], [3, 3]]")
    assert "lies inside obstacle 'p' inflated by the robot's clearance 0.5" in error.message


def test_margin_and_closed_doors_keep_the_polygon() -> None:
    world = _world("[[5, 5], [8, 5], [8, 8]]")
    wider = world.with_margin(0.5)
    assert wider.obstacles[0].polygon == world.obstacles[0].polygon
    assert wider.inflated_polygons()[0][1].vertices[0] == (4.0, 4.0)


def test_the_command_line_refuses_a_non_convex_polygon_with_exit_2(tmp_path) -> None:
    world = tmp_path / "w.yaml"
    world.write_text(HEAD + "  - {name: L, polygon: [[3, 3], [6, 3], [6, 6], [5, 4], [3, 6]]}\n")
    mission = tmp_path / "m.ltl"
    mission.write_text("F GoTo(2, 2)\n")
    result = run_itmp("check", mission, world)
    assert result.returncode == 2
    assert "w.yaml:4:" in result.stderr and "vertex 4 (5, 4)" in result.stderr and "Traceback" not in result.stderr


@pytest.mark.parametrize(
    ("polygon", "message"),
    [
        ("[[4, 1], [6, 4], [6, 1], [4, 4]]", "the polygon crosses itself or doubles back (its area is zero)"),  # a bow-tie
        ("[[4, 1], [6, 1], [5, 3], [6, 1]]", "the polygon crosses itself or doubles back (its area is zero)"),
        ("[[0, 0], [1, 1], [2, 2]]", "a polygon needs at least 3 vertices that are not all on one line"),
    ],
)
def test_a_polygon_of_no_area_is_refused_for_what_it_is(polygon: str, message: str) -> None:
    """Found by a new-user trial: a symmetric bow-tie was called 'all on one line'."""
    assert message in str(_error(polygon))


def test_polygon_beside_x_and_y_says_they_exclude_each_other() -> None:
    error = str(_error("[[5, 5], [8, 5], [8, 8]], x: [0, 1], y: [0, 1]"))
    assert "an obstacle is a polygon or x and y, not both: 'x' beside 'polygon'" in error
    assert "did you mean" not in error
