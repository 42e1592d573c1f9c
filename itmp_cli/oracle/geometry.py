"""Exact shortest paths among axis-aligned rectangles: the ground truth the MILP planner is tested against.

The robot's reference point must stay in the closed workspace and out of the *open* interior of every
(inflated) obstacle, so it may run along obstacle edges, squeeze through a zero-width slit where two
obstacles touch along an edge, and pass through a point where two obstacles touch at corners
(docs/semantics.md). Both oracles search a finite graph that provably contains an optimal path: the
Euclidean one networkx's Dijkstra on a visibility graph, the Manhattan one an A* over the Hanan grid
that is never built as a whole (it has O(n²) nodes for n obstacles, of which A* visits few).
``chain_cost`` reuses one graph for a whole sequence of legs.
"""

from __future__ import annotations

import heapq
import math
from bisect import bisect_left, bisect_right
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import accumulate
from typing import Protocol

from ..world import Rect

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
    # per layer: candidate -> (index in its stage, node path from the candidate reached before it)
    back: list[dict[Pt, tuple[int, list[Pt]]]] = []
    for layer in layers:
        found = graph.search(reached, [c for _, c in layer])
        hops = {c: (i, found[c][1]) for i, c in layer if c in found}
        reached = {c: found[c][0] for c in hops}
        if not reached:
            return None
        back.append(hops)
    here = min(reached, key=lambda c: (reached[c], c))
    cost = reached[here]
    choices: list[int] = []
    legs: list[Path] = []
    for hops in reversed(back):
        index, nodes = hops[here]
        points = _bends_only(nodes)
        choices.append(index)
        legs.append(Path(math.fsum(distance(a, b) for a, b in zip(points, points[1:])), points))
        here = nodes[0]
    return Chain(cost, tuple(reversed(choices)), tuple(reversed(legs)))


class Graph(Protocol):
    def search(self, sources: dict[Pt, float], targets: Sequence[Pt]) -> dict[Pt, tuple[float, list[Pt]]]:
        """Each reachable target's least ``cost of a source + distance from it``, with the node path
        from that source; unreachable targets are left out."""
        ...


# --------------------------------------------------------------------------- Manhattan: the Hanan grid


class _HananGrid:
    """The free part of the Hanan grid through the terminals, the obstacle edges and the workspace sides.

    It contains an optimal rectilinear path: no obstacle edge runs strictly between two neighbouring
    grid lines, so every parallel line between them meets the same open interiors (and the two grid
    lines meet no more). Sliding all segments of an optimal path that lie on one such line to either
    grid line keeps the path free and changes its length linearly, so one of the two does not lengthen
    it; repeating this puts every segment on the grid.

    Edge tests are exact: along a grid line a gap between neighbouring lines lies either wholly inside
    an obstacle's open interior or wholly outside it. Blocked gaps are marked per line with difference
    arrays (O(n) per obstacle); a line's free gaps are summed up the first time the search reaches it.
    """

    def __init__(self, terminals: Sequence[Pt], workspace: Rect, obstacles: Sequence[Rect]):
        boxes = _boxes_meeting(workspace, obstacles)
        self.xs = _grid_lines(workspace.x.lo, workspace.x.hi, [p[0] for p in terminals], [c for b in boxes for c in b[:2]])
        self.ys = _grid_lines(workspace.y.lo, workspace.y.hi, [p[1] for p in terminals], [c for b in boxes for c in b[2:]])
        # marks[j][g]: +1/-1 where obstacles start/stop covering gap g of the row y = ys[j] (columns alike)
        self._row_marks: dict[int, list[int]] = {}
        self._column_marks: dict[int, list[int]] = {}
        for x_lo, x_hi, y_lo, y_hi in boxes:
            for lines, gaps, marks, width in (
                (_lines_strictly_inside(self.ys, y_lo, y_hi), _gaps_inside(self.xs, x_lo, x_hi), self._row_marks, len(self.xs)),
                (
                    _lines_strictly_inside(self.xs, x_lo, x_hi),
                    _gaps_inside(self.ys, y_lo, y_hi),
                    self._column_marks,
                    len(self.ys),
                ),
            ):
                if gaps:
                    for line in lines:
                        line_marks = marks.setdefault(line, [0] * width)
                        line_marks[gaps.start] += 1
                        line_marks[gaps.stop] -= 1
        self._row_free: dict[int, list[bool]] = {}
        self._column_free: dict[int, list[bool]] = {}

    @staticmethod
    def _free_gaps(cache: dict[int, list[bool]], marks: dict[int, list[int]], line: int, width: int) -> list[bool]:
        gaps = cache.get(line)
        if gaps is None:
            line_marks = marks.get(line)
            gaps = [True] * (width - 1) if line_marks is None else [b == 0 for b in accumulate(line_marks[:-1])]
            cache[line] = gaps
        return gaps

    def _cell(self, p: Pt) -> tuple[int, int]:
        """The grid indices of a terminal (every terminal lies on a grid line of each axis)."""
        return bisect_left(self.xs, p[0]), bisect_left(self.ys, p[1])

    def search(self, sources: dict[Pt, float], targets: Sequence[Pt]) -> dict[Pt, tuple[float, list[Pt]]]:
        """A* from all sources at once for the shortest path with the fewest bends, until every target is
        settled or nothing is left to reach.

        A state is a grid node and the axis it was entered along, the cost the pair (length, bends),
        compared in that order. The heuristic, the L1 distance to the nearest target, is consistent, so
        a state's cost is final when it leaves the queue, for every target. Among equal costs the deeper
        state goes first, which on open ground follows one path instead of flooding the rectangle of
        equally short ones.
        """
        if not targets:
            return {}
        xs, ys = self.xs, self.ys
        n_x, n_y = len(xs), len(ys)
        goal_cells = [self._cell(t) for t in targets]
        goal_points = [(xs[i], ys[j]) for i, j in goal_cells]

        def estimate(i: int, j: int) -> float:
            x, y = xs[i], ys[j]
            return min(abs(x - gx) + abs(y - gy) for gx, gy in goal_points)

        State = tuple[int, int, int]  # i, j, axis entered along (NO_AXIS at a source)
        best: dict[State, tuple[float, int]] = {}
        parent: dict[State, State | None] = {}
        queue: list[tuple[float, int, float, State]] = []

        def push(state: State, length: float, bends: int, before: State | None) -> None:
            if (length, bends) < best.get(state, (math.inf, 0)):
                best[state], parent[state] = (length, bends), before
                heapq.heappush(queue, (length + estimate(state[0], state[1]), bends, -length, state))

        for (sx, sy), cost in sorted(sources.items()):
            push((*self._cell((sx, sy)), _NO_AXIS), cost, 0, None)
        settled: set[State] = set()
        reached: dict[tuple[int, int], State] = {}
        left = set(goal_cells)
        while queue and left:
            _, bends, negative_length, state = heapq.heappop(queue)
            if state in settled:
                continue
            settled.add(state)
            i, j, entered = state
            if (i, j) in left:
                left.discard((i, j))
                reached[i, j] = state
            length = -negative_length
            row = self._free_gaps(self._row_free, self._row_marks, j, n_x)
            column = self._free_gaps(self._column_free, self._column_marks, i, n_y)
            for axis, there_i, there_j, passable in (
                (0, i + 1, j, i + 1 < n_x and row[i]),
                (0, i - 1, j, i > 0 and row[i - 1]),
                (1, i, j + 1, j + 1 < n_y and column[j]),
                (1, i, j - 1, j > 0 and column[j - 1]),
            ):
                if passable and (there := (there_i, there_j, axis)) not in settled:
                    step = abs(xs[there_i] - xs[i]) + abs(ys[there_j] - ys[j])
                    turn = int(entered != axis and entered != _NO_AXIS)
                    push(there, length + step, bends + turn, state)
        found: dict[Pt, tuple[float, list[Pt]]] = {}
        for t, cell in zip(targets, goal_cells):
            state = reached.get(cell)
            if state is not None:
                nodes: list[Pt] = []
                walk: State | None = state
                while walk is not None:
                    nodes.append((xs[walk[0]], ys[walk[1]]))
                    walk = parent[walk]
                found[t] = (best[state][0], nodes[::-1])
        return found


_NO_AXIS = 2
"""The axis of a search's source state (0 is x, 1 is y): its first move is no bend. A shortest path never
reverses, so the axis alone tells a bend."""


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


_VIRTUAL_ORIGIN = "virtual origin"
"""A node label that cannot clash with the coordinate-pair nodes of the visibility graph."""


class _VisibilityGraph:
    """Terminals and free obstacle corners, joined where the straight segment between them is free.

    A shortest path is taut, so it bends only at a point whose free neighbourhood is not convex. Away
    from obstacle corners the free space near a point is an intersection of closed half-planes (the
    obstacle edges and workspace sides through it), a convex cone, so workspace corners and crossings
    of obstacle edges with each other or with the workspace boundary are never needed as bends.
    """

    def __init__(self, terminals: Sequence[Pt], workspace: Rect, obstacles: Sequence[Rect]):
        import networkx  # only Euclidean distances need it: kept off the start-up path

        boxes = _boxes_meeting(workspace, obstacles)
        corners = ((x, y) for x_lo, x_hi, y_lo, y_hi in boxes for x in (x_lo, x_hi) for y in (y_lo, y_hi))
        vertices = list(dict.fromkeys([*terminals, *(c for c in corners if free(c, workspace, obstacles))]))
        self.graph = networkx.Graph()
        self.graph.add_nodes_from(vertices)
        for i, p in enumerate(vertices):
            self.graph.add_weighted_edges_from(
                (p, q, math.dist(p, q)) for q in vertices[i + 1 :] if _segment_is_free(p, q, boxes)
            )

    def search(self, sources: dict[Pt, float], targets: Sequence[Pt]) -> dict[Pt, tuple[float, list[Pt]]]:
        """Dijkstra from a virtual origin joined to each source by an edge weighing the source's cost."""
        import networkx

        self.graph.add_weighted_edges_from((_VIRTUAL_ORIGIN, p, cost) for p, cost in sources.items())
        try:
            distances, paths = networkx.single_source_dijkstra(self.graph, _VIRTUAL_ORIGIN)
        finally:
            self.graph.remove_node(_VIRTUAL_ORIGIN)
        return {t: (distances[t], paths[t][1:]) for t in targets if t in distances}


def side_rule_holds(p: Pt, q: Pt, obstacle: Rect) -> bool:
    """Both ends of pq on one side of ``obstacle``: the encoding's (sufficient) condition for a free step."""
    return (
        max(p[0], q[0]) <= obstacle.x.lo
        or min(p[0], q[0]) >= obstacle.x.hi
        or max(p[1], q[1]) <= obstacle.y.lo
        or min(p[1], q[1]) >= obstacle.y.hi
    )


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


GraphBuilder = Callable[[Sequence[Pt], Rect, Sequence[Rect]], Graph]


def _manhattan(p: Pt, q: Pt) -> float:
    return abs(q[0] - p[0]) + abs(q[1] - p[1])


_METRICS: dict[str, tuple[GraphBuilder, Callable[[Pt, Pt], float]]] = {
    "manhattan": (_HananGrid, _manhattan),
    "euclidean": (_VisibilityGraph, math.dist),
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
    found = build_graph([start, goal], workspace, obstacles).search({start: 0.0}, [goal])
    if goal not in found:
        return None
    points = _bends_only(found[goal][1])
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
