"""Points, segments and boxes among the obstacles: where the reference point may be, and which straight
segments stay free (docs/semantics.md: out of every open interior, on obstacle edges allowed).

The shortest-path graphs (``hanan.py``, ``visibility.py``) and the façade over them (``geometry.py``)
share these tests.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..world import ConvexPolygon, Pt, Rect

Box = tuple[float, float, float, float]
"""An obstacle as plain floats ``(x_lo, x_hi, y_lo, y_hi)``, so the inner loops avoid attribute lookups."""


def free(p: Pt, workspace: Rect, obstacles: Sequence[Rect | ConvexPolygon]) -> bool:
    """Whether the reference point may be at ``p``: inside the workspace, outside every open interior."""
    return workspace.contains(p) and not any(o.strictly_contains(p) for o in obstacles)


VECTORISED_FROM = 100_000
"""Point-obstacle pairs from which ``free_points`` tests them with numpy (loaded then) instead of one by one."""


def free_points(points: Sequence[Pt], workspace: Rect, obstacles: Sequence[Rect]) -> list[Pt]:
    """The points of ``points`` that are ``free``, in order; many against many obstacles at once with numpy."""
    if len(points) * len(obstacles) < VECTORISED_FROM:
        return [p for p in points if free(p, workspace, obstacles)]
    import numpy as np

    inside = [p for p in points if workspace.contains(p)]
    xy = np.array(inside, dtype=float).reshape(-1, 2)
    x, y = xy[:, 0, None], xy[:, 1, None]
    blocked = np.zeros(len(inside), dtype=bool)
    boxes = np.array([(o.x.lo, o.x.hi, o.y.lo, o.y.hi) for o in obstacles], dtype=float)
    for chunk in range(0, len(boxes), 512):  # a bounded matrix of points against obstacles at a time
        b = boxes[chunk : chunk + 512]
        blocked |= ((b[:, 0] < x) & (x < b[:, 1]) & (b[:, 2] < y) & (y < b[:, 3])).any(axis=1)
    return [p for p, hit in zip(inside, blocked.tolist()) if not hit]


def as_point(p: Pt) -> Pt:
    """Coordinates as floats, so that ``(1, 2)`` and ``(1.0, 2.0)`` name one graph node."""
    return (float(p[0]), float(p[1]))


def boxes_meeting(workspace: Rect, obstacles: Sequence[Rect]) -> list[Box]:
    """The obstacles whose open interior meets the workspace, as plain float tuples."""
    return [
        (o.x.lo, o.x.hi, o.y.lo, o.y.hi)
        for o in obstacles
        if o.x.lo < workspace.x.hi and o.x.hi > workspace.x.lo and o.y.lo < workspace.y.hi and o.y.hi > workspace.y.lo
    ]


def box_meets(box: Box, workspace: Rect) -> bool:
    """Whether the open box meets the workspace."""
    x_lo, x_hi, y_lo, y_hi = box
    return x_lo < workspace.x.hi and x_hi > workspace.x.lo and y_lo < workspace.y.hi and y_hi > workspace.y.lo


def segment_is_free(p: Pt, q: Pt, boxes: Sequence[Box]) -> bool:
    """Whether segment pq avoids every open box, by Liang–Barsky clipping against the open box.

    The workspace needs no test: it is convex and both ends lie in it. A segment along a box's edge has
    a zero direction component on that axis and is decided exactly. One that only touches a corner clips
    to a single parameter value; should rounding make it seem to enter, nothing is lost, because that
    corner is a graph vertex and the path through it is as short.
    """
    (px, py), (qx, qy) = p, q
    dx, dy = qx - px, qy - py
    left, right, bottom, top = min(px, qx), max(px, qx), min(py, qy), max(py, qy)
    for x_lo, x_hi, y_lo, y_hi in boxes:
        if x_hi <= left or x_lo >= right or y_hi <= bottom or y_lo >= top:
            continue
        enter, leave = 0.0, 1.0
        for origin, step, lo, hi in ((px, dx, x_lo, x_hi), (py, dy, y_lo, y_hi)):
            if step == 0:
                continue  # the bounding-box test has put this coordinate strictly inside (lo, hi)
            t_lo, t_hi = (lo - origin) / step, (hi - origin) / step
            enter, leave = max(enter, min(t_lo, t_hi)), min(leave, max(t_lo, t_hi))
        if leave > enter:
            return False
    return True


def enters_polygon(p: Pt, q: Pt, polygon: ConvexPolygon) -> bool:
    """Whether segment pq meets the open interior of a convex polygon: clipped against each edge's open
    inner half-plane ``nx·x + ny·y < offset``, a part of positive length must remain. A segment that only
    touches a vertex leaves none; should rounding keep a sliver, the path through that vertex is as short."""
    dx, dy = q[0] - p[0], q[1] - p[1]
    enter, leave = 0.0, 1.0
    for nx, ny, off in polygon.edges:
        start, rate = nx * p[0] + ny * p[1] - off, nx * dx + ny * dy  # inside while start + t·rate < 0
        if rate == 0:
            if start >= 0:
                return False
            continue
        t = -start / rate
        if rate > 0:
            leave = min(leave, t)
        else:
            enter = max(enter, t)
        if leave <= enter:
            return False
    return leave > enter
