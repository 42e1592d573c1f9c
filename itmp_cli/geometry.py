"""Exact shortest paths among axis-aligned rectangles: the ground truth the MILP planner is tested against.

The robot's reference point must stay in the closed workspace and out of the *open* interior of every
(inflated) obstacle, so it may run along obstacle edges, squeeze through a zero-width slit where two
obstacles touch along an edge, and pass through a point where two obstacles touch at corners
(docs/semantics.md). Both oracles build a finite graph that provably contains an optimal path and hand
it to networkx's Dijkstra; ``chain_cost`` reuses one graph for a whole sequence of legs.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import accumulate

import networkx as nx

from .world import Rect

Pt = tuple[float, float]
Box = tuple[float, float, float, float]
"""An obstacle as plain floats ``(x_lo, x_hi, y_lo, y_hi)``, so the inner loops avoid attribute lookups."""


@dataclass(frozen=True)
class Path:
    """A shortest path: its length in the metric it was computed in and its bend points."""

    length: float
    points: tuple[Pt, ...]
    """Start ... goal; consecutive duplicates and points in the middle of a straight run are removed."""


def free(p: Pt, workspace: Rect, obstacles: Sequence[Rect]) -> bool:
    """Whether the reference point may be at ``p``: inside the workspace, outside every open interior."""
    return workspace.contains(p) and not any(o.strictly_contains(p) for o in obstacles)


def manhattan_shortest_path(start: Pt, goal: Pt, workspace: Rect, obstacles: Sequence[Rect]) -> Path | None:
    """The exact shortest rectilinear (L1) path, or None if an end is not free or the goal is unreachable."""
    return _shortest_path(start, goal, workspace, obstacles, "manhattan")


def euclidean_shortest_path(start: Pt, goal: Pt, workspace: Rect, obstacles: Sequence[Rect]) -> Path | None:
    """The exact shortest straight-line (L2) path, or None if an end is not free or the goal is unreachable."""
    return _shortest_path(start, goal, workspace, obstacles, "euclidean")


_VIRTUAL_ORIGIN = "virtual origin of chain_cost"
"""A node label that cannot clash with the coordinate-pair nodes of the graphs."""


@dataclass(frozen=True)
class Chain:
    """The cheapest visit of one candidate per stage, in order."""

    cost: float
    choices: tuple[int, ...]
    """Index of the chosen candidate in each stage."""
    legs: tuple[Path, ...]
    """The shortest path of each leg: start to the first choice, then choice to choice."""


def chain_cost(
    start: Pt,
    stages: Sequence[Sequence[Pt]],
    workspace: Rect,
    obstacles: Sequence[Rect],
    metric: str = "manhattan",
) -> float | None:
    """Least total length of visiting one candidate of every stage in order, starting at ``start``."""
    chain = chain_path(start, stages, workspace, obstacles, metric)
    return None if chain is None else chain.cost


def chain_path(
    start: Pt,
    stages: Sequence[Sequence[Pt]],
    workspace: Rect,
    obstacles: Sequence[Rect],
    metric: str = "manhattan",
) -> Chain | None:
    """The cheapest visit of one candidate of every stage in order, starting at ``start``.

    A layered dynamic programme: a virtual origin joined to each candidate reached so far, with the cost
    of reaching it as the edge weight, turns every layer into one Dijkstra run on a shared graph.
    Candidates that are not free are ignored; None if ``start`` is not free or some stage is unreachable.
    """
    build_graph, distance = _metric(metric)
    origin = _as_point(start)
    if not free(origin, workspace, obstacles):
        return None
    layers = [[(i, c) for i, c in enumerate(map(_as_point, stage)) if free(c, workspace, obstacles)] for stage in stages]
    graph = build_graph([origin, *(c for layer in layers for _, c in layer)], workspace, obstacles)
    reached: dict[Pt, float] = {origin: 0.0}
    # per layer: candidate -> (index in its stage, predecessor point, node path from the predecessor)
    back: list[dict[Pt, tuple[int, Pt, list[Pt]]]] = []
    for layer in layers:
        graph.add_weighted_edges_from((_VIRTUAL_ORIGIN, p, cost) for p, cost in reached.items())
        distances, paths = nx.single_source_dijkstra(graph, _VIRTUAL_ORIGIN)
        graph.remove_node(_VIRTUAL_ORIGIN)
        hops = {c: (i, paths[c][1], paths[c][1:]) for i, c in layer if c in distances}
        reached = {c: distances[c] for c in hops}
        if not reached:
            return None
        back.append(hops)
    here = min(reached, key=lambda c: (reached[c], c))
    cost = reached[here]
    choices: list[int] = []
    legs: list[Path] = []
    for hops in reversed(back):
        index, before, nodes = hops[here]
        points = _bends_only(nodes)
        choices.append(index)
        legs.append(Path(math.fsum(distance(a, b) for a, b in zip(points, points[1:])), points))
        here = before
    return Chain(cost, tuple(reversed(choices)), tuple(reversed(legs)))


# --------------------------------------------------------------------------- Manhattan: the Hanan grid


def _hanan_graph(terminals: Sequence[Pt], workspace: Rect, obstacles: Sequence[Rect]) -> nx.Graph:
    """The free part of the Hanan grid through the terminals, the obstacle edges and the workspace sides.

    It contains an optimal rectilinear path: no obstacle edge runs strictly between two neighbouring
    grid lines, so every parallel line between them meets the same open interiors (and the two grid
    lines meet no more). Sliding all segments of an optimal path that lie on one such line to either
    grid line keeps the path free and changes its length linearly, so one of the two does not lengthen
    it; repeating this puts every segment on the grid.

    Edge tests are exact: along a grid line a gap between neighbouring lines lies either wholly inside
    an obstacle's open interior or wholly outside it. Blocked gaps are counted per line with difference
    arrays, so building costs O(n) per obstacle plus O(grid) in total.
    """
    boxes = _boxes_meeting(workspace, obstacles)
    xs = _grid_lines(workspace.x.lo, workspace.x.hi, [p[0] for p in terminals], [c for b in boxes for c in b[:2]])
    ys = _grid_lines(workspace.y.lo, workspace.y.hi, [p[1] for p in terminals], [c for b in boxes for c in b[2:]])
    # blocked_along_row[j][g]: +1/-1 marks where obstacles start/stop covering gap g of the row y = ys[j]
    blocked_along_row = [[0] * len(xs) for _ in ys]
    blocked_along_column = [[0] * len(ys) for _ in xs]
    for x_lo, x_hi, y_lo, y_hi in boxes:
        x_lines, x_gaps = _lines_strictly_inside(xs, x_lo, x_hi), _gaps_inside(xs, x_lo, x_hi)
        y_lines, y_gaps = _lines_strictly_inside(ys, y_lo, y_hi), _gaps_inside(ys, y_lo, y_hi)
        if x_gaps:
            for j in y_lines:
                blocked_along_row[j][x_gaps.start] += 1
                blocked_along_row[j][x_gaps.stop] -= 1
        if y_gaps:
            for i in x_lines:
                blocked_along_column[i][y_gaps.start] += 1
                blocked_along_column[i][y_gaps.stop] -= 1
    graph = nx.Graph()
    graph.add_nodes_from(terminals)
    for y, marks in zip(ys, blocked_along_row):
        graph.add_weighted_edges_from(
            ((xs[g], y), (xs[g + 1], y), xs[g + 1] - xs[g])
            for g, blockers in enumerate(accumulate(marks[:-1]))
            if blockers == 0
        )
    for x, marks in zip(xs, blocked_along_column):
        graph.add_weighted_edges_from(
            ((x, ys[g]), (x, ys[g + 1]), ys[g + 1] - ys[g])
            for g, blockers in enumerate(accumulate(marks[:-1]))
            if blockers == 0
        )
    return graph


def _grid_lines(lo: float, hi: float, *coordinate_lists: Sequence[float]) -> list[float]:
    """Sorted distinct coordinates, clipped to the workspace's [lo, hi]: where the grid lines run."""
    return sorted({min(max(c, lo), hi) for coordinates in coordinate_lists for c in coordinates} | {lo, hi})


def _lines_strictly_inside(lines: list[float], lo: float, hi: float) -> range:
    """Indices of the lines in the open interval (lo, hi)."""
    return range(bisect_right(lines, lo), bisect_left(lines, hi))


def _gaps_inside(lines: list[float], lo: float, hi: float) -> range:
    """Indices g of the gaps (lines[g], lines[g+1]) within [lo, hi]."""
    return range(bisect_left(lines, lo), bisect_right(lines, hi) - 1)


# --------------------------------------------------------------------------- Euclidean: the visibility graph


def _visibility_graph(terminals: Sequence[Pt], workspace: Rect, obstacles: Sequence[Rect]) -> nx.Graph:
    """Terminals and free obstacle corners, joined where the straight segment between them is free.

    A shortest path is taut, so it bends only at a point whose free neighbourhood is not convex. Away
    from obstacle corners the free space near a point is an intersection of closed half-planes (the
    obstacle edges and workspace sides through it), a convex cone, so workspace corners and crossings
    of obstacle edges with each other or with the workspace boundary are never needed as bends.
    """
    boxes = _boxes_meeting(workspace, obstacles)
    corners = ((x, y) for x_lo, x_hi, y_lo, y_hi in boxes for x in (x_lo, x_hi) for y in (y_lo, y_hi))
    vertices = list(dict.fromkeys([*terminals, *(c for c in corners if free(c, workspace, obstacles))]))
    graph = nx.Graph()
    graph.add_nodes_from(vertices)
    for i, p in enumerate(vertices):
        graph.add_weighted_edges_from(
            (p, q, math.dist(p, q)) for q in vertices[i + 1 :] if _segment_is_free(p, q, boxes)
        )
    return graph


def side_rule_holds(p: Pt, q: Pt, obstacle: Rect) -> bool:
    """Both ends of pq on one side of ``obstacle``: the encoding's (sufficient) condition for a free step."""
    return (max(p[0], q[0]) <= obstacle.x.lo or min(p[0], q[0]) >= obstacle.x.hi
            or max(p[1], q[1]) <= obstacle.y.lo or min(p[1], q[1]) >= obstacle.y.hi)


def _segment_is_free(p: Pt, q: Pt, boxes: Sequence[Box]) -> bool:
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


# --------------------------------------------------------------------------- shared plumbing


GraphBuilder = Callable[[Sequence[Pt], Rect, Sequence[Rect]], nx.Graph]


def _manhattan(p: Pt, q: Pt) -> float:
    return abs(q[0] - p[0]) + abs(q[1] - p[1])


_METRICS: dict[str, tuple[GraphBuilder, Callable[[Pt, Pt], float]]] = {
    "manhattan": (_hanan_graph, _manhattan),
    "euclidean": (_visibility_graph, math.dist),
}


def _metric(name: str) -> tuple[GraphBuilder, Callable[[Pt, Pt], float]]:
    try:
        return _METRICS[name]
    except KeyError:
        raise ValueError(f"unknown metric {name!r}; use one of {', '.join(_METRICS)}") from None


def _shortest_path(start: Pt, goal: Pt, workspace: Rect, obstacles: Sequence[Rect], metric: str) -> Path | None:
    build_graph, distance = _metric(metric)
    start, goal = _as_point(start), _as_point(goal)
    if not (free(start, workspace, obstacles) and free(goal, workspace, obstacles)):
        return None
    if start == goal:
        return Path(0.0, (start,))
    graph = build_graph([start, goal], workspace, obstacles)
    try:
        _, nodes = nx.bidirectional_dijkstra(graph, start, goal)
    except nx.NetworkXNoPath:
        return None
    points = _bends_only(nodes)
    return Path(math.fsum(distance(a, b) for a, b in zip(points, points[1:])), points)


def _bends_only(points: Sequence[Pt]) -> tuple[Pt, ...]:
    """Drop points in the middle of a straight run: the grid path visits every grid line it crosses."""
    kept = [points[0]]
    for here, after in zip(points[1:], points[2:]):
        before = kept[-1]
        ax, ay, bx, by = here[0] - before[0], here[1] - before[1], after[0] - here[0], after[1] - here[1]
        if ax * by - ay * bx != 0 or ax * bx + ay * by <= 0:
            kept.append(here)
    kept.append(points[-1])
    return tuple(kept)


def _boxes_meeting(workspace: Rect, obstacles: Sequence[Rect]) -> list[Box]:
    """The obstacles whose open interior meets the workspace, as plain float tuples."""
    return [
        (o.x.lo, o.x.hi, o.y.lo, o.y.hi)
        for o in obstacles
        if o.x.lo < workspace.x.hi and o.x.hi > workspace.x.lo and o.y.lo < workspace.y.hi and o.y.hi > workspace.y.lo
    ]


def _as_point(p: Pt) -> Pt:
    """Coordinates as floats, so that ``(1, 2)`` and ``(1.0, 2.0)`` name one graph node."""
    return (float(p[0]), float(p[1]))
