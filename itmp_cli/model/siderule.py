"""The encoder's side rule: a step is free when both its ends lie on one side of every obstacle.

The rows that encode it are ``obstacles.py``'s; this is the rule itself, for points: which obstacles a
solution's steps break (the lazy rounds, ``obstacles.py``) and which lie between a first plan's task
poses (``planning/attempt.py``). The checker has its own, exact test.
"""

from __future__ import annotations

from ..world import ConvexPolygon, Pt, Rect


def side_rule_holds(p: Pt, q: Pt, obstacle: Rect | ConvexPolygon) -> bool:
    """Both ends of pq on one side of ``obstacle`` (for a polygon, in one edge's closed outer half-plane):
    the encoding's (sufficient) condition for a free step."""
    if isinstance(obstacle, ConvexPolygon):
        return any(nx * p[0] + ny * p[1] >= off and nx * q[0] + ny * q[1] >= off for nx, ny, off in obstacle.edges)
    return (
        max(p[0], q[0]) <= obstacle.x.lo
        or min(p[0], q[0]) >= obstacle.x.hi
        or max(p[1], q[1]) <= obstacle.y.lo
        or min(p[1], q[1]) >= obstacle.y.hi
    )
