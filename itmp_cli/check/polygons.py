"""The checker's polygon test: does the robot's footprint, swept along a step, overlap a convex polygon?

Written apart from the encoder (which uses the polygon grown by the footprint and one half-plane per
edge): here the swept footprint itself, the convex hull of the axis-aligned squares at both ends, is
tested against the polygon by the separating-axis theorem. Two convex shapes have disjoint interiors if
and only if their projections onto the normal of some edge of one of them overlap in at most a point.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..world import Pt


def swept_square(a: Pt, b: Pt, half: float) -> list[Pt]:
    """The corners of the squares of half-side ``half`` centred at ``a`` and at ``b``: their convex hull is
    the region the footprint covers while it moves from ``a`` to ``b`` without turning."""
    return [(p[0] + dx, p[1] + dy) for p in (a, b) for dx in (-half, half) for dy in (-half, half)]


def _axes(shape: Sequence[Pt]) -> list[Pt]:
    """The normals of a convex polygon's edges, its vertices given in either orientation."""
    return [(q[1] - p[1], p[0] - q[0]) for p, q in zip(shape, [*shape[1:], shape[0]]) if p != q]


def overlaps_interior(a: Pt, b: Pt, half: float, polygon: Sequence[Pt]) -> bool:
    """Whether the footprint (a square of half-side ``half``) swept from ``a`` to ``b`` meets the open
    interior of the convex ``polygon``: no axis among the swept shape's edge normals (x, y and the normal
    of ab) and the polygon's separates their projections."""
    swept = swept_square(a, b, half)
    axes = [(1.0, 0.0), (0.0, 1.0), (b[1] - a[1], a[0] - b[0]), *_axes(polygon)]
    for nx, ny in axes:
        if nx == 0 and ny == 0:
            continue
        s = [nx * x + ny * y for x, y in swept]
        p = [nx * x + ny * y for x, y in polygon]
        if max(s) <= min(p) or max(p) <= min(s):
            return False
    return True
