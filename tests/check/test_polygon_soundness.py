"""The polygon side rule against the checker: whenever the encoding's clause holds for a step, the
checker accepts it; and the checker's separating-axis test agrees with an independent exact clipping of
the two shapes (Sutherland–Hodgman over fractions) and with dense sampling."""

from __future__ import annotations

from fractions import Fraction

from hypothesis import given, settings
from hypothesis import strategies as st

from itmp_cli.check.polygons import overlaps_interior, swept_square
from itmp_cli.check.trace import TOLERANCE
from itmp_cli.model.siderule import side_rule_holds
from itmp_cli.world import ConvexPolygon, convex_hull

coordinate = st.integers(-20, 20)
point = st.tuples(coordinate, coordinate)


@st.composite
def convex_polygons(draw) -> ConvexPolygon:
    """The hull of a right triangle (so there is an interior) and a few more random whole points."""
    (x, y), w, h = draw(point), draw(st.integers(1, 12)), draw(st.integers(-12, 12).filter(bool))
    extra = draw(st.lists(point, max_size=5))
    return ConvexPolygon(convex_hull([(float(px), float(py)) for px, py in [(x, y), (x + w, y), (x, y + h), *extra]]))


def _clip(subject: list[tuple[Fraction, Fraction]], clip: list[tuple[Fraction, Fraction]]):
    """Sutherland–Hodgman: the part of the convex ``subject`` inside the counter-clockwise convex ``clip``."""
    out = subject
    for a, b in zip(clip, clip[1:] + clip[:1]):
        inside = lambda p, a=a, b=b: (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0
        points, out = out, []
        for p, q in zip(points, points[1:] + points[:1]):
            if inside(q):
                if not inside(p):
                    out.append(_cut(p, q, a, b))
                out.append(q)
            elif inside(p):
                out.append(_cut(p, q, a, b))
        if not out:
            return []
    return out


def _cut(p, q, a, b):
    """Where segment pq crosses the line ab."""
    d1 = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
    d2 = (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0])
    t = d1 / (d1 - d2)
    return (p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]))


def _area(points) -> Fraction:
    return abs(sum((a[0] * b[1] - a[1] * b[0] for a, b in zip(points, points[1:] + points[:1])), Fraction(0))) / 2


def _exactly_overlaps(a, b, half: Fraction, polygon: ConvexPolygon) -> bool:
    """Interiors meet iff the intersection has positive area (both shapes have interiors)."""
    swept = convex_hull([(Fraction(x), Fraction(y)) for x, y in swept_square(a, b, half)])
    exact = [(Fraction(x), Fraction(y)) for x, y in polygon.vertices]
    return _area(_clip(list(swept), exact)) > 0


@settings(max_examples=300)
@given(convex_polygons(), point, point, st.integers(0, 6))
def test_the_side_rule_implies_the_checker_accepts(polygon: ConvexPolygon, a, b, c: int) -> None:
    a, b = (float(a[0]), float(a[1])), (float(b[0]), float(b[1]))
    if side_rule_holds(a, b, polygon.inflated(c)):
        assert not overlaps_interior(a, b, max(c - TOLERANCE, 0.0), polygon.vertices)
        assert not overlaps_interior(a, b, float(c), polygon.vertices)  # not even touching beyond the boundary


@settings(max_examples=300)
@given(convex_polygons(), point, point, st.integers(1, 12))
def test_the_separating_axis_test_agrees_with_exact_clipping(polygon: ConvexPolygon, a, b, twice_half: int) -> None:
    half = Fraction(twice_half, 2)
    a, b = (float(a[0]), float(a[1])), (float(b[0]), float(b[1]))
    assert overlaps_interior(a, b, float(half), polygon.vertices) == _exactly_overlaps(a, b, half, polygon)


@settings(max_examples=100)
@given(convex_polygons(), point, point, st.integers(1, 6))
def test_a_sampled_footprint_inside_the_polygon_is_an_overlap(polygon: ConvexPolygon, a, b, c: int) -> None:
    """Dense sampling finds overlaps only (a missed one is no proof): every one it finds the test finds."""
    inside = False
    for i in range(21):
        t = i / 20
        x, y = a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])
        for u in range(-4, 5):
            for v in range(-4, 5):
                inside |= polygon.strictly_contains((x + c * u / 4, y + c * v / 4))
    if inside:
        assert overlaps_interior((float(a[0]), float(a[1])), (float(b[0]), float(b[1])), float(c), polygon.vertices)


def test_a_slanted_step_past_a_corner_is_decided_exactly() -> None:
    """The square's corner, not its side, meets a slanted edge: x + y <= 10 inside, footprint half-side 1
    at (6, 6): its corner (5, 5) touches the edge (allowed); at (5.9, 5.9) it enters."""
    triangle = ConvexPolygon(((0.0, 0.0), (10.0, 0.0), (0.0, 10.0)))
    assert not overlaps_interior((6.0, 6.0), (6.0, 20.0), 1.0, triangle.vertices)
    assert overlaps_interior((5.9, 5.9), (5.9, 20.0), 1.0, triangle.vertices)
    assert side_rule_holds((6.0, 6.0), (6.0, 20.0), triangle.inflated(1.0))
    assert not side_rule_holds((5.9, 5.9), (5.9, 20.0), triangle.inflated(1.0))
