"""Exact shortest Manhattan distances between the points each robot of a fleet can be at: its start,
its home, and the poses of the events a mission makes certain. The path-cover bound (``cover.py``) and
the first plan's split of jobs over the robots (``allocation.py``) read the same tables.
"""

from __future__ import annotations

import math
from bisect import bisect_left
from collections.abc import Sequence

import numpy as np

from ..world import Pt, Rect, Robot, World
from .geometry import distance_table
from .plane import as_point, free

INF = math.inf


class LegLengths:
    """Exact shortest Manhattan distances between the points each robot can be at, one table per robot."""

    def __init__(self, world: World, events: Sequence[dict[str, tuple[Pt, ...]]]):
        """``events``: for each event, the points each robot that may do it can be at then."""
        # Robots of one size and margin see the same obstacles and poses: one table for all of them.
        alike: dict[tuple[float, float], list[Robot]] = {}
        for r in world.robots:
            alike.setdefault((r.size, r.margin), []).append(r)
        self.tables: dict[str, dict[Pt, dict[Pt, float]]] = {}
        for group in alike.values():
            points = [p for r in group for p in (r.start, r.home_point, *(p for poses in events for p in poses.get(r.name, ())))]
            obstacles = [box for _, box in world.inflated_obstacles(group[0])]
            table = grid_distances([as_point(p) for p in points], world.workspace, obstacles)
            self.tables.update((r.name, table) for r in group)

    def between(self, robot: str, a: tuple[Pt, ...], b: tuple[Pt, ...]) -> float:
        table = self.tables[robot]
        return min((table.get(as_point(p), {}).get(as_point(q), INF) for p in a for q in b), default=INF)


MAX_GRID = 200_000
"""Hanan grids up to this many nodes are searched by scipy's Dijkstra, larger ones by geometry's A*."""


def grid_distances(points: list[Pt], workspace: Rect, obstacles: list[Rect]) -> dict[Pt, dict[Pt, float]]:
    """The exact Manhattan distance between every two free, connected points: geometry.distance_table's
    answer, computed by ``scipy.sparse.csgraph.dijkstra`` over the Hanan grid (the lines through the
    points, the obstacles' edges and the workspace's sides, which holds a shortest path: hanan.py)
    from all points at once. An edge between two neighbouring nodes is blocked when an obstacle's open
    interior holds it: between neighbouring lines, a gap lies wholly inside an obstacle's span or outside."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    nodes = list(dict.fromkeys(p for p in points if free(p, workspace, obstacles)))
    xs = _lines(workspace.x.lo, workspace.x.hi, [p[0] for p in nodes], [(o.x.lo, o.x.hi) for o in obstacles])
    ys = _lines(workspace.y.lo, workspace.y.hi, [p[1] for p in nodes], [(o.y.lo, o.y.hi) for o in obstacles])
    if len(xs) * len(ys) > MAX_GRID:
        return distance_table(nodes, workspace, obstacles)
    gx, gy = np.array(xs), np.array(ys)
    across = np.zeros((len(xs) - 1, len(ys)), dtype=bool)  # the edge from (x_i, y_j) to (x_i+1, y_j) is blocked
    along = np.zeros((len(xs), len(ys) - 1), dtype=bool)  # the edge from (x_i, y_j) to (x_i, y_j+1) is blocked
    for o in obstacles:
        span_x, span_y = (o.x.lo <= gx[:-1]) & (gx[1:] <= o.x.hi), (o.y.lo <= gy[:-1]) & (gy[1:] <= o.y.hi)
        inside_x, inside_y = (o.x.lo < gx) & (gx < o.x.hi), (o.y.lo < gy) & (gy < o.y.hi)
        across |= span_x[:, None] & inside_y[None, :]
        along |= inside_x[:, None] & span_y[None, :]
    index = np.arange(len(xs) * len(ys)).reshape(len(xs), len(ys))
    rows, cols, weights = [], [], []
    for blocked, a, b, step in (
        (across, index[:-1, :], index[1:, :], np.diff(gx)[:, None] + 0 * gy[None, :]),
        (along, index[:, :-1], index[:, 1:], 0 * gx[:, None] + np.diff(gy)[None, :]),
    ):
        keep = ~blocked
        rows.append(a[keep])
        cols.append(b[keep])
        weights.append(step[keep])
    size = len(xs) * len(ys)
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))), shape=(size, size)).tocsr()
    at = [int(index[bisect_left(xs, p[0]), bisect_left(ys, p[1])]) for p in nodes]
    found = dijkstra(graph, directed=False, indices=at)[:, at] if nodes else np.zeros((0, 0))
    return {p: {q: float(found[i, j]) for j, q in enumerate(nodes) if math.isfinite(found[i, j])} for i, p in enumerate(nodes)}


def _lines(lo: float, hi: float, points: list[float], edges: list[tuple[float, float]]) -> list[float]:
    """The grid lines of one axis inside [lo, hi]."""
    return sorted(v for v in {lo, hi, *points, *(e for pair in edges for e in pair)} if lo <= v <= hi)
