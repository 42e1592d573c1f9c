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

import functools
import heapq
import math
from bisect import bisect_left, bisect_right, insort
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

from ..world import ConvexPolygon, Pt, Rect

Box = tuple[float, float, float, float]
"""An obstacle as plain floats ``(x_lo, x_hi, y_lo, y_hi)``, so the inner loops avoid attribute lookups."""


@dataclass(frozen=True)
class Path:
    """A shortest path: its length in the metric it was computed in and its bend points."""

    length: float
    points: tuple[Pt, ...]
    """Start ... goal; consecutive duplicates and points in the middle of a straight run are removed."""


def free(p: Pt, workspace: Rect, obstacles: Sequence[Rect | ConvexPolygon]) -> bool:
    """Whether the reference point may be at ``p``: inside the workspace, outside every open interior."""
    return workspace.contains(p) and not any(o.strictly_contains(p) for o in obstacles)


def manhattan_shortest_path(start: Pt, goal: Pt, workspace: Rect, obstacles: Sequence[Rect | ConvexPolygon]) -> Path | None:
    """The exact shortest rectilinear (L1) path, or None if an end is not free or the goal is unreachable."""
    return _shortest_path(start, goal, workspace, obstacles, "manhattan")


MAX_BOX_TARGETS = 400
"""A box whose edges cross more grid lines than this is not measured exactly (the search settles every target)."""


def manhattan_distance_to_box(
    start: Pt, box: tuple[float, float, float, float], workspace: Rect, obstacles: Sequence[Rect]
) -> float | None:
    """The exact L1 distance from ``start`` to the nearest point of the closed box (x_lo, x_hi, y_lo, y_hi)
    among the obstacles; 0 inside it; None when it cannot be measured (unreachable, or too many targets).

    Exact on the grid's nodes: the box's corners are terminals, so its edges are grid lines, and the
    sliding argument of ``_HananGrid`` moves a path's last stretch to a node on the box's boundary."""
    x_lo, x_hi, y_lo, y_hi = box
    origin = _as_point(start)
    if x_lo <= origin[0] <= x_hi and y_lo <= origin[1] <= y_hi:
        return 0.0
    corners = [(x, y) for x in (x_lo, x_hi) for y in (y_lo, y_hi) if workspace.contains((x, y))]
    grid = _HananGrid([origin, *corners], workspace, obstacles)
    edge = [(x, y) for x in grid.xs if x_lo <= x <= x_hi for y in (y_lo, y_hi)]
    edge += [(x, y) for y in grid.ys if y_lo <= y <= y_hi for x in (x_lo, x_hi)]
    targets = sorted({p for p in edge if free(p, workspace, obstacles)})
    if not targets or len(targets) > MAX_BOX_TARGETS or not free(origin, workspace, obstacles):
        return None
    found = grid.search({origin: 0.0}, targets)
    return min((cost for cost, _ in found.values()), default=None)


def euclidean_shortest_path(start: Pt, goal: Pt, workspace: Rect, obstacles: Sequence[Rect | ConvexPolygon]) -> Path | None:
    """The exact shortest straight-line (L2) path, or None if an end is not free or the goal is unreachable;
    the obstacles may be convex polygons too (the Manhattan searches take rectangles only)."""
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
    build_graph, distance = _metric(metric, obstacles)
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


@dataclass(frozen=True)
class StepChain:
    """The visit of one candidate per stage with the least length, and among those the fewest steps."""

    cost: float
    steps: int
    """Steps of the legs plus each stage's own (``after`` and ``in_place`` of ``fewest_step_chain``)."""
    choices: tuple[int, ...]
    legs: tuple[tuple[Pt, ...], ...]
    """Per leg: the point it starts from, then the end of each of its steps (just the point: no step)."""


def fewest_step_chain(
    start: Pt,
    stages: Sequence[Sequence[Pt]],
    workspace: Rect,
    obstacles: Sequence[Rect],
    after: Sequence[int],
    in_place: Callable[[int, int | None, int], int],
) -> StepChain | None:
    """The cheapest visit of one candidate of every stage in order (Manhattan), and among the cheapest
    the one with the fewest steps, every step a straight segment that keeps the side rule.

    A stage adds ``after[s]`` steps of its own when its leg has steps, and ``in_place(s, previous, index)``
    steps when the leg has none (the candidate is where the previous stage's candidate ``previous`` is,
    None for the start). A layered dynamic programme over (cost, steps), compared in that order: each layer
    is one multi-source ``_HananGrid.fewest_steps``. None if ``start`` is not free or a stage is unreachable.
    """
    origin = _as_point(start)
    if not free(origin, workspace, obstacles):
        return None
    layers = [[(i, c) for i, c in enumerate(map(_as_point, stage)) if free(c, workspace, obstacles)] for stage in stages]
    grid = _HananGrid([origin, *(c for layer in layers for _, c in layer)], workspace, obstacles)
    span = grid.xs[-1] - grid.xs[0] + grid.ys[-1] - grid.ys[0]
    # The states of a layer are its candidates (index, point), each with its best (cost, steps) and a way
    # back: the position of the state before it in the previous layer, and the leg's points.
    before: list[tuple[int | None, Pt]] = [(None, origin)]
    labels: list[tuple[float, int] | None] = [(0.0, 0)]
    back: list[list[tuple[int, tuple[Pt, ...]] | None]] = []
    for s, layer in enumerate(layers):
        tolerance = 1e-9 * (1.0 + span + max(label[0] for label in labels if label is not None))
        sources: dict[Pt, tuple[float, int]] = {}
        source_of: dict[Pt, int] = {}  # the state a leg with steps from that point continues
        for n, ((_, p), label) in enumerate(zip(before, labels)):
            if label is not None and (p not in sources or _before(label, sources[p], tolerance)):
                sources[p], source_of[p] = label, n
        stays: list[list[tuple[tuple[float, int], tuple[int, tuple[Pt, ...]]]]] = []
        enough: dict[Pt, int] = {}  # a leg with steps must beat staying put
        for i, c in layer:
            stay = [
                ((label[0], label[1] + in_place(s, j, i)), (n, (c,)))
                for n, ((j, p), label) in enumerate(zip(before, labels))
                if label is not None and p == c
            ]
            stays.append(stay)
            for (_, steps), _ in stay:
                enough[c] = min(enough.get(c, _FAR), steps - after[s])
        found = grid.fewest_steps(sources, [c for _, c in layer], enough)
        new_labels: list[tuple[float, int] | None] = []
        hops: list[tuple[int, tuple[Pt, ...]] | None] = []
        for (_, c), stay in zip(layer, stays):
            options = list(stay)
            if c in found:
                cost, steps, points = found[c]
                options.append(((cost, steps + after[s]), (source_of[points[0]], tuple(points))))
            if not options:
                new_labels.append(None)
                hops.append(None)
                continue
            cheapest = min(cost for (cost, _), _ in options)
            label, hop = min((o for o in options if o[0][0] <= cheapest + tolerance), key=lambda o: o[0][1])
            new_labels.append(label)
            hops.append(hop)
        if all(label is None for label in new_labels):
            return None
        before, labels = layer, new_labels
        back.append(hops)
    reached = [(label, n) for n, label in enumerate(labels) if label is not None]
    cheapest = min(label[0] for label, _ in reached)
    tolerance = 1e-9 * (1.0 + span + cheapest)
    (cost, steps), here = min(
        ((label, n) for label, n in reached if label[0] <= cheapest + tolerance), key=lambda o: (o[0][1], o[1])
    )
    choices: list[int] = []
    legs: list[tuple[Pt, ...]] = []
    for layer, hops in zip(reversed(layers), reversed(back)):
        hop = hops[here]
        assert hop is not None
        choices.append(layer[here][0])
        here, points = hop
        legs.append(points)
    return StepChain(cost, steps, tuple(reversed(choices)), tuple(reversed(legs)))


def _before(a: tuple[float, int], b: tuple[float, int], tolerance: float) -> bool:
    """(cost, steps) a strictly before b: cheaper by more than the tolerance, or as cheap with fewer steps."""
    return a[0] < b[0] - tolerance or (a[0] <= b[0] + tolerance and a[1] < b[1])


def distance_table(points: Sequence[Pt], workspace: Rect, obstacles: Sequence[Rect]) -> dict[Pt, dict[Pt, float]]:
    """The exact Manhattan distance between every two of ``points`` that are free and connected: one
    grid for all of them and one search from each (for orders over a few task poses, oracle/tours.py)."""
    nodes = list(dict.fromkeys(_as_point(p) for p in points if free(p, workspace, obstacles)))
    grid = _HananGrid(nodes, workspace, obstacles)
    return {p: {q: found[0] for q, found in grid.search({p: 0.0}, nodes).items()} for p in nodes}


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
    an obstacle's open interior or wholly outside it. The blocked gaps of each line, and the blocked
    cells of each strip between two columns, are kept as sorted intervals (``_Blocked``), so the grid
    costs memory in proportion to the obstacles times the lines they cross, never rows times columns,
    and no single operation grows with the grid's area (a timer signal can stop a search at once).
    The searches keep their labels in dicts of the nodes they reach.
    """

    def __init__(self, terminals: Sequence[Pt], workspace: Rect, obstacles: Sequence[Rect]):
        boxes = _boxes_meeting(workspace, obstacles)
        self.xs = xs = _grid_lines(workspace.x.lo, workspace.x.hi, [p[0] for p in terminals], [c for b in boxes for c in b[:2]])
        self.ys = ys = _grid_lines(workspace.y.lo, workspace.y.hi, [p[1] for p in terminals], [c for b in boxes for c in b[2:]])
        self._rows, self._columns, self._strips = _Blocked(), _Blocked(), _Blocked()
        """Blocked gaps of the row y = ys[j] (indices into xs), of the column x = xs[i], and blocked cells
        of the strip between xs[i] and xs[i+1] (indices into ys)."""
        for x_lo, x_hi, y_lo, y_hi in boxes:
            x_gaps, y_gaps = _gaps_inside(xs, x_lo, x_hi), _gaps_inside(ys, y_lo, y_hi)
            if x_gaps and y_gaps:
                self._rows.add(_lines_strictly_inside(ys, y_lo, y_hi), x_gaps)
                self._columns.add(_lines_strictly_inside(xs, x_lo, x_hi), y_gaps)
                self._strips.add(x_gaps, y_gaps)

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
        nearest = _nearest(list(dict.fromkeys((xs[i], ys[j]) for i, j in goal_cells)))

        def estimate(i: int, j: int) -> float:
            return nearest(xs[i], ys[j])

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
        rows, columns = self._rows, self._columns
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
            east, west = rows.sides(j, i)
            north, south = columns.sides(i, j)
            for axis, there_i, there_j, passable in (
                (0, i + 1, j, i + 1 < n_x and east),
                (0, i - 1, j, i > 0 and west),
                (1, i, j + 1, j + 1 < n_y and north),
                (1, i, j - 1, j > 0 and south),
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

    # ------------------------------------------------------------------ fewest steps among the shortest paths

    def fewest_steps(
        self, sources: dict[Pt, tuple[float, int]], targets: Sequence[Pt], enough: dict[Pt, int] | None = None
    ) -> dict[Pt, tuple[float, int, list[Pt]]]:
        """For each target reached from a source by at least one step, the least (cost, steps) in that order
        and the ends of the steps, from the source to the target.

        A source is a (cost, steps) pair; a path from it adds its length to the cost and its number of
        steps to the steps. A step is a straight segment between two grid nodes whose bounding box meets no
        obstacle's interior (the side rule of docs/encoding.md). ``enough[t]``: a number of steps at which a
        path to ``t`` is of no more interest (the search stops looking for one there).

        Exact (docs/encoding.md, "Fewest steps among the shortest paths"): the distance field ``d`` of the
        sources over the grid is exact; a path of steps is shortest iff every step is *tight*,
        ``d(q) = d(p) + |pq|``, and a step p -> q is tight and free iff every cell of its box is free with
        ``d`` growing along every grid edge of the box in the step's direction (or, for a step along a grid
        line, along every edge of it). The fewest tight steps are a breadth-first search whose levels are
        found by sweeps.
        """
        xs, ys = self.xs, self.ys
        n_y = len(ys)
        goals: dict[int, list[Pt]] = {}
        for t in targets:
            i, j = self._cell(t)
            goals.setdefault(i * n_y + j, []).append(t)
        start: dict[int, tuple[float, int]] = {}
        for p, label in sources.items():
            i, j = self._cell(p)
            k = i * n_y + j
            if k not in start or label < start[k]:
                start[k] = label
        if not goals or not start:
            return {}
        inf = math.inf
        scale = max(abs(xs[0]), abs(xs[-1]), abs(ys[0]), abs(ys[-1]), xs[-1] - xs[0] + ys[-1] - ys[0])
        eps = 1e-9 * (1.0 + scale + max(cost for cost, _ in start.values()))
        dist = self._distance_field({k: cost for k, (cost, _) in start.items()}, list(goals), eps)
        east, north, orient = self._tight(dist, eps)
        sweeps = [_Sweep(self, orient, code) for code in set(orient.values())]

        caps = {k: min((enough or {}).get(t, _FAR) for t in ts) for k, ts in goals.items()}
        pending: dict[int, list[int]] = {}
        for k, (cost, steps) in start.items():
            if cost <= dist.get(k, inf) + eps:  # a source dearer than the field starts no shortest path
                pending.setdefault(steps, []).append(k)
        if not pending:
            return {}
        label: dict[int, int] = {}
        pred: dict[int, int] = {}
        hits: dict[int, tuple[int, int]] = {}
        level = min(pending)
        frontier: list[int] = []
        while True:
            for k in pending.pop(level, ()):
                if k not in label:
                    label[k] = level
                    frontier.append(k)
            wanted = [g for g in goals if g not in hits and g in dist and level + 1 < caps[g]]
            if not wanted:
                break
            if not frontier:
                if not pending:
                    break
                level = min(pending)
                continue
            reached: list[tuple[int, int]] = []
            _walk(frontier, east, north, n_y, reached)  # first: among equals, a node keeps a step along a line
            for sweep in sweeps:
                sweep.run(frontier, reached)
            level += 1
            frontier = []
            for k, source in reached:
                if k in goals and k not in hits:
                    hits[k] = (level, source)
                if k not in label:
                    label[k] = level
                    pred[k] = source
                    frontier.append(k)
        found: dict[Pt, tuple[float, int, list[Pt]]] = {}
        for g, (steps, source) in hits.items():
            nodes = [g, source]
            while nodes[-1] in pred:
                nodes.append(pred[nodes[-1]])
            points = [(xs[k // n_y], ys[k % n_y]) for k in reversed(nodes)]
            for t in goals[g]:
                found[t] = (dist[g], steps, points)
        return found

    def _distance_field(self, sources: dict[int, float], goals: list[int], eps: float) -> dict[int, float]:
        """A* from the sources (node -> cost) until every goal is settled and the estimate passes the
        largest goal distance: every node on a shortest path to a goal then has its exact distance.

        Returns the distances of the settled nodes, in the order they were settled."""
        xs, ys = self.xs, self.ys
        n_x, n_y = len(xs), len(ys)
        nearest = _nearest(list(dict.fromkeys((xs[k // n_y], ys[k % n_y]) for k in goals)))
        rows, columns = self._rows, self._columns
        inf = math.inf
        dist: dict[int, float] = {}
        tentative: dict[int, float] = {}  # the nodes in the queue, not yet settled
        queue: list[tuple[float, float, int]] = []
        for k, cost in sources.items():
            tentative[k] = cost
            heapq.heappush(queue, (cost + nearest(xs[k // n_y], ys[k % n_y]), cost, k))
        left, limit = set(goals), inf
        push, pop = heapq.heappush, heapq.heappop
        while queue:
            f, g, k = pop(queue)
            if f > limit:
                break
            if k in dist or g > tentative[k]:
                continue
            dist[k] = g
            del tentative[k]
            if k in left:
                left.discard(k)
                if not left:
                    limit = max(dist[t] for t in goals) + eps
            i, j = divmod(k, n_y)
            x, y = xs[i], ys[j]
            east, west = rows.sides(j, i)
            north, south = columns.sides(i, j)
            for there, passable, there_x, there_y in (
                (k + n_y, east and i + 1 < n_x, xs[i + 1] if i + 1 < n_x else x, y),
                (k - n_y, west and i > 0, xs[i - 1] if i > 0 else x, y),
                (k + 1, north and j + 1 < n_y, x, ys[j + 1] if j + 1 < n_y else y),
                (k - 1, south and j > 0, x, ys[j - 1] if j > 0 else y),
            ):
                if passable and there not in dist:
                    reach = g + (abs(there_x - x) + abs(there_y - y))
                    if reach < tentative.get(there, inf):
                        tentative[there] = reach
                        push(queue, (reach + nearest(there_x, there_y), reach, there))
        return dist

    def _tight(self, dist: dict[int, float], eps: float) -> tuple[dict[int, int], dict[int, int], dict[int, int]]:
        """Which grid edges the distance grows along, and the direction of every cell whose edges all agree.

        ``east[k]`` is +1 when ``d`` grows by the edge's length from node k to its east neighbour, -1 when it
        grows westwards; ``north`` likewise; an edge that is blocked, not settled at both ends, or not tight
        has no entry. ``orient[k]`` is the direction (sx, sy) coded as ``_ORIENT[(sx, sy)]`` of the free cell
        whose lower-left node is k, when its bottom and top edges grow in x-direction sx and its left and
        right edges in y-direction sy.
        """
        xs, ys = self.xs, self.ys
        n_x, n_y = len(xs), len(ys)
        rows, columns, strips = self._rows, self._columns, self._strips
        east: dict[int, int] = {}
        north: dict[int, int] = {}
        for k, d in dist.items():
            i, j = divmod(k, n_y)
            if i + 1 < n_x and k + n_y in dist and rows.is_open(j, i):
                grow, width = dist[k + n_y] - d, xs[i + 1] - xs[i]
                if abs(grow - width) <= eps:
                    east[k] = 1
                elif abs(grow + width) <= eps:
                    east[k] = -1
            if j + 1 < n_y and k + 1 in dist and columns.is_open(i, j):
                grow, height = dist[k + 1] - d, ys[j + 1] - ys[j]
                if abs(grow - height) <= eps:
                    north[k] = 1
                elif abs(grow + height) <= eps:
                    north[k] = -1
        orient: dict[int, int] = {}
        for k, sx in east.items():
            sy = north.get(k)
            if sy and east.get(k + 1) == sx and north.get(k + n_y) == sy:
                i, j = divmod(k, n_y)
                if strips.is_open(i, j):
                    orient[k] = _ORIENT[sx, sy]
        return east, north, orient


class _Blocked:
    """Per grid line, the gaps obstacles block (or per strip between two columns, the blocked cells), as
    half-open index intervals: merged and sorted the first time the line is asked about.

    Memory grows with the obstacle-line incidences only; a test is a bisection in the line's intervals.
    """

    __slots__ = ("_added", "_merged")

    def __init__(self) -> None:
        self._added: dict[int, list[tuple[int, int]]] = {}
        self._merged: dict[int, tuple[list[int], list[int]]] = {}

    def add(self, lines: range, gaps: range) -> None:
        """Block ``gaps`` on every one of ``lines``."""
        span = (gaps.start, gaps.stop)
        added = self._added
        for line in lines:
            spans = added.get(line)
            if spans is None:
                added[line] = [span]
            else:
                spans.append(span)

    def _line(self, line: int) -> tuple[list[int], list[int]]:
        """The starts and the stops of the line's blocked intervals, disjoint, apart and sorted."""
        merged = self._merged.get(line)
        if merged is None:
            starts: list[int] = []
            stops: list[int] = []
            for start, stop in sorted(self._added.pop(line, ())):
                if stops and start <= stops[-1]:
                    stops[-1] = max(stops[-1], stop)
                else:
                    starts.append(start)
                    stops.append(stop)
            merged = self._merged[line] = (starts, stops)
        return merged

    def is_open(self, line: int, gap: int) -> bool:
        """Whether ``gap`` of ``line`` is free."""
        starts, stops = self._merged.get(line) or self._line(line)
        k = bisect_right(starts, gap)
        return k == 0 or stops[k - 1] <= gap

    def sides(self, line: int, node: int) -> tuple[bool, bool]:
        """Whether the gaps after and before ``node`` on ``line`` are free (the caller checks the ends).

        One bisection for both: the last interval starting at or before the node is the only one that can
        hold the gap after it, and, unless it starts at the node, the gap before it (intervals are apart,
        so the one before an interval starting at the node ends short of it)."""
        starts, stops = self._merged.get(line) or self._line(line)
        k = bisect_right(starts, node)
        if k == 0:
            return True, True
        stop = stops[k - 1]
        return stop <= node, stop < node or starts[k - 1] == node


def _nearest(points: list[Pt]) -> Callable[[float, float], float]:
    """The L1 distance from (x, y) to the nearest of ``points``: the searches' heuristic."""
    if len(points) == 1:
        ((gx, gy),) = points
        return lambda x, y: abs(x - gx) + abs(y - gy)
    return lambda x, y: min(abs(x - gx) + abs(y - gy) for gx, gy in points)


_FAR = 1 << 30
"""A number of steps no path needs."""

_ORIENT = {(1, 1): 1, (1, -1): 2, (-1, 1): 3, (-1, -1): 4}


class _Sweep:
    """One breadth-first level of the fewest-steps search for the steps of one direction with a box.

    In the direction's own frame (columns numbered along sx, rows along sy), a step from the node
    (a, b) to (i, j), a < i, b < j, is tight and free iff every cell of its box is a good cell of this
    direction; with ``down[c][j]`` the number of good cells of strip c directly below row j, that is
    ``b >= j - down[c][j]`` for every strip c between a and i. Rows are swept in order; along a row a
    running maximum of ``b - j`` over the columns passed (each column's highest frontier node below the
    row) is reset when a strip's ``down`` falls short of it, and every node it survives to is reached.
    A column whose own next strip falls short can never start a step again, so it is dropped.
    """

    def __init__(self, grid: _HananGrid, orient: dict[int, int], code: int):
        self.n_y = n_y = len(grid.ys)
        self.code, self.orient = code, orient
        sx, sy = next(pair for pair, c in _ORIENT.items() if c == code)
        cells = [k for k, c in orient.items() if c == code]
        i_lo, i_hi = min(k // n_y for k in cells), max(k // n_y for k in cells) + 1
        j_lo, j_hi = min(k % n_y for k in cells), max(k % n_y for k in cells) + 1
        self.columns = list(range(i_lo, i_hi + 1)) if sx > 0 else list(range(i_hi, i_lo - 1, -1))
        self.rows = list(range(j_lo, j_hi + 1)) if sy > 0 else list(range(j_hi, j_lo - 1, -1))
        self.column_at = {i: q for q, i in enumerate(self.columns)}
        self.row_at = {j: p for p, j in enumerate(self.rows)}
        self._down: dict[int, list[int]] = {}

    def down(self, q: int) -> list[int]:
        """For the strip between column positions q-1 and q: the good cells directly below each row position."""
        runs = self._down.get(q)
        if runs is None:
            strip = min(self.columns[q - 1], self.columns[q])
            runs, run = [0], 0
            for p in range(1, len(self.rows)):
                run = run + 1 if self.orient.get(strip * self.n_y + min(self.rows[p - 1], self.rows[p])) == self.code else 0
                runs.append(run)
            self._down[q] = runs
        return runs

    def run(self, frontier: list[int], reached: list[tuple[int, int]]) -> None:
        """Append (node, the frontier node it is reached from) for every node one step of this kind away."""
        n_y, columns, column_at, row_at = self.n_y, self.columns, self.column_at, self.row_at
        by_row: dict[int, list[tuple[int, int]]] = {}
        for k in frontier:
            q, p = column_at.get(k // n_y), row_at.get(k % n_y)
            if q is not None and p is not None:
                by_row.setdefault(p, []).append((q, k))
        if not by_row:
            return
        last_column = len(columns) - 1
        down, cached = self.down, self._down
        best: dict[int, tuple[int, int]] = {}  # column position -> (row position, frontier node) of its highest
        active: list[int] = []
        last_row = max(by_row)
        for p in range(min(by_row), len(self.rows)):
            if active:
                j = self.rows[p]
                kept: list[int] = []
                gain, source = None, -1  # the running maximum of b - p and the node it belongs to
                t, n = 0, len(active)
                q = active[0]
                while True:
                    room = -1 if q == last_column else (cached.get(q + 1) or down(q + 1))[p]  # good cells below, next strip
                    if t < n and active[t] == q:
                        b, node = best[q]
                        if room >= p - b:
                            kept.append(q)
                            if gain is None or b - p > gain:
                                gain, source = b - p, node
                        else:
                            del best[q]
                        t += 1
                    if gain is not None and room >= -gain:
                        q += 1
                        reached.append((columns[q] * n_y + j, source))
                        continue
                    gain = None
                    if t >= n:
                        break
                    q = active[t]
                active = kept
            for q, node in by_row.get(p, ()):
                if q not in best:
                    insort(active, q)
                best[q] = (p, node)
            if not active and p >= last_row:
                break


def _walk(frontier: list[int], east: dict[int, int], north: dict[int, int], n_y: int, reached: list[tuple[int, int]]) -> None:
    """The steps along a grid line: from each frontier node as far as the distance keeps growing.

    Edges leaving the grid have no entry in ``east`` or ``north``, so a walk stops at the grid's ends
    (a north edge never wraps into the next column: the top node of a column has none)."""
    for move, edges, sign in ((n_y, east, 1), (-n_y, east, -1), (1, north, 1), (-1, north, -1)):
        seen: set[int] = set()
        for start in frontier:
            here = start
            while edges.get(here if move > 0 else here + move) == sign:
                here += move
                if here in seen:
                    break
                seen.add(here)
                reached.append((here, start))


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

    def __init__(
        self,
        terminals: Sequence[Pt],
        workspace: Rect,
        obstacles: Sequence[Rect | ConvexPolygon],
        length: Callable[[Pt, Pt], float] = math.dist,
    ):
        import networkx  # only visibility graphs need it: kept off the start-up path

        boxes = _boxes_meeting(workspace, [o for o in obstacles if isinstance(o, Rect)])
        # a convex polygon's corners are its vertices, and its free neighbourhood elsewhere is a half-plane
        polygons = [o for o in obstacles if isinstance(o, ConvexPolygon) and _box_meets(o.box, workspace)]
        corners = [(x, y) for x_lo, x_hi, y_lo, y_hi in boxes for x in (x_lo, x_hi) for y in (y_lo, y_hi)]
        corners += [v for o in polygons for v in o.vertices]
        vertices = list(dict.fromkeys([*terminals, *(c for c in corners if free(c, workspace, obstacles))]))
        self.graph = networkx.Graph()
        self.graph.add_nodes_from(vertices)
        for i, p in enumerate(vertices):
            self.graph.add_weighted_edges_from(
                (p, q, length(p, q))
                for q in vertices[i + 1 :]
                if _segment_is_free(p, q, boxes) and not any(_enters_polygon(p, q, o) for o in polygons)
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


def _enters_polygon(p: Pt, q: Pt, polygon: ConvexPolygon) -> bool:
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


def _box_meets(box: Box, workspace: Rect) -> bool:
    x_lo, x_hi, y_lo, y_hi = box
    return x_lo < workspace.x.hi and x_hi > workspace.x.lo and y_lo < workspace.y.hi and y_hi > workspace.y.lo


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


def _metric(name: str, obstacles: Sequence[Rect | ConvexPolygon]) -> tuple[GraphBuilder, Callable[[Pt, Pt], float]]:
    """The graph and edge length of a metric. Manhattan among polygons is the visibility graph with L1
    edge lengths: shortcutting a path by a free straight segment never makes it longer in any norm, and
    shortcutting leads to the taut path of its homotopy class, which bends only at obstacle vertices; so
    some visibility-graph path is as short in L1 as any free path (tests/oracle: it equals the Hanan
    grid's exact distance on rectangle worlds). Among rectangles alone the Hanan grid is faster."""
    try:
        found = _METRICS[name]
    except KeyError:
        raise ValueError(f"unknown metric {name!r}; use one of {', '.join(_METRICS)}") from None
    if name == "manhattan" and any(isinstance(o, ConvexPolygon) for o in obstacles):
        return functools.partial(_VisibilityGraph, length=_manhattan), _manhattan
    return found


def _shortest_path(start: Pt, goal: Pt, workspace: Rect, obstacles: Sequence[Rect], metric: str) -> Path | None:
    build_graph, distance = _metric(metric, obstacles)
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
