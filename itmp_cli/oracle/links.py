"""The fewest steps that reach a place, whatever their length: why a bounded mission has no plan.

A step is a straight segment that keeps the side rule (docs/encoding.md): for every inflated obstacle,
both ends lie on one side of it. Whether it does depends only on how each end compares with the
obstacles' edges, so moving a point down to the grid line below it (the lines through every edge,
the workspace's sides, the start and the place) keeps every step that held: a path of n steps through
any points becomes one of n steps through grid nodes. The fewest steps over the grid's nodes, found
breadth first, are therefore exact.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..world import Rect
from .geometry import Pt

UNREACHABLE = 10**9
"""The answer for a place that no number of steps reaches (walled off, or inside the clearance)."""
MAX_NODES = 4_000
"""Larger grids are not searched (the search is quadratic in the nodes): the answer is then None."""


Place = tuple[float, float, float, float]
"""x_lo, x_hi, y_lo, y_hi: a region, or a point when lo == hi."""


def fewest_steps_to(start: Pt, place: Place, workspace: Rect, obstacles: Sequence[Rect], most: int) -> int | None:
    """The fewest steps from ``start`` to a point of ``place``, if at most ``most``; ``most + 1`` when more
    are needed; UNREACHABLE when no number of steps reaches it; None when the grid is too large to search."""
    x_lo, x_hi, y_lo, y_hi = place
    xs = _lines(workspace.x.lo, workspace.x.hi, [start[0], x_lo, x_hi], [(r.x.lo, r.x.hi) for r in obstacles])
    ys = _lines(workspace.y.lo, workspace.y.hi, [start[1], y_lo, y_hi], [(r.y.lo, r.y.hi) for r in obstacles])
    if len(xs) * len(ys) > MAX_NODES:
        return None
    px, py = (a.ravel() for a in np.meshgrid(np.array(xs), np.array(ys), indexing="ij"))
    boxes = np.array([(r.x.lo, r.x.hi, r.y.lo, r.y.hi) for r in obstacles]).reshape(-1, 4)
    inside = (
        (px[:, None] > boxes[:, 0]) & (px[:, None] < boxes[:, 1]) & (py[:, None] > boxes[:, 2]) & (py[:, None] < boxes[:, 3])
    ).any(1)
    goal = (px >= x_lo) & (px <= x_hi) & (py >= y_lo) & (py <= y_hi) & ~inside
    origin = int(np.flatnonzero((px == start[0]) & (py == start[1]))[0])
    if inside[origin]:
        return UNREACHABLE
    if goal[origin]:
        return 0
    if not goal.any():
        return UNREACHABLE
    seen = inside.copy()
    seen[origin] = True
    frontier = [origin]
    for steps in range(1, most + 1):
        reached = np.zeros_like(seen)
        for p in frontier:
            reached |= _one_step(px[p], py[p], px, py, boxes)
        reached &= ~seen
        if (reached & goal).any():
            return steps
        frontier = np.flatnonzero(reached).tolist()
        if not frontier:
            return UNREACHABLE
        seen |= reached
    return most + 1


def _one_step(x: float, y: float, px: np.ndarray, py: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """The nodes a single side-rule step from (x, y) reaches: no obstacle's interior meets the step's box."""
    lo_x, hi_x = np.minimum(px, x), np.maximum(px, x)
    lo_y, hi_y = np.minimum(py, y), np.maximum(py, y)
    meets = (
        (lo_x[:, None] < boxes[:, 1])
        & (hi_x[:, None] > boxes[:, 0])
        & (lo_y[:, None] < boxes[:, 3])
        & (hi_y[:, None] > boxes[:, 2])
    )
    return ~meets.any(1)


def _lines(lo: float, hi: float, points: list[float], edges: list[tuple[float, float]]) -> list[float]:
    """The grid lines of one axis inside [lo, hi]."""
    values = {lo, hi, *points, *(e for pair in edges for e in pair)}
    return sorted(v for v in values if lo <= v <= hi)
