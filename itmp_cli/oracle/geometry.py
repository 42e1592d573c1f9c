"""Exact shortest paths among axis-aligned rectangles: the ground truth the MILP planner is tested against.

The robot's reference point must stay in the closed workspace and out of the *open* interior of every
(inflated) obstacle, so it may run along obstacle edges, squeeze through a zero-width slit where two
obstacles touch along an edge, and pass through a point where two obstacles touch at corners
(docs/semantics.md). Both oracles search a finite graph that provably contains an optimal path: the
Euclidean one networkx's Dijkstra on a visibility graph (``visibility.py``), the Manhattan one an A*
over the Hanan grid (``hanan.py``) that is never built as a whole. This module is what the other
stages call: paths, chains of legs (``chain_cost`` reuses one graph for a whole sequence of legs),
chains with the fewest steps (``steps.py``), distance tables and the distance to a box.
"""

from __future__ import annotations

import contextlib
import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol

from ..world import ConvexPolygon, Pt, Rect
from .hanan import HananGrid, as_arrays
from .plane import as_point, free, free_points
from .steps import FAR, fewest_steps
from .visibility import VisibilityGraph


@dataclass(frozen=True)
class Path:
    """A shortest path: its length in the metric it was computed in and its bend points."""

    length: float
    points: tuple[Pt, ...]
    """Start ... goal; consecutive duplicates and points in the middle of a straight run are removed."""


def manhattan_shortest_path(start: Pt, goal: Pt, workspace: Rect, obstacles: Sequence[Rect | ConvexPolygon]) -> Path | None:
    """The exact shortest rectilinear (L1) path, or None if an end is not free or the goal is unreachable."""
    return _shortest_path(start, goal, workspace, obstacles, "manhattan")


ALL_OVER = 40
"""The weight (``hanan.as_arrays``) of a search that settles the whole grid, three states a node, against
one that settles the corridor of a leg (measured on fleet and realmap tables, docs/benchmarks.md)."""
MAX_BOX_TARGETS = 400
"""A box whose edges cross more grid lines than this is not measured exactly (the search settles every target)."""


def manhattan_distance_to_box(
    start: Pt, box: tuple[float, float, float, float], workspace: Rect, obstacles: Sequence[Rect]
) -> float | None:
    """The exact L1 distance from ``start`` to the nearest point of the closed box (x_lo, x_hi, y_lo, y_hi)
    among the obstacles; 0 inside it; None when it cannot be measured (unreachable, or too many targets).

    Exact on the grid's nodes: the box's corners are terminals, so its edges are grid lines, and the
    sliding argument of ``HananGrid`` moves a path's last stretch to a node on the box's boundary."""
    x_lo, x_hi, y_lo, y_hi = box
    origin = as_point(start)
    if x_lo <= origin[0] <= x_hi and y_lo <= origin[1] <= y_hi:
        return 0.0
    corners = [(x, y) for x in (x_lo, x_hi) for y in (y_lo, y_hi) if workspace.contains((x, y))]
    grid = HananGrid([origin, *corners], workspace, obstacles)
    edge = [(x, y) for x in grid.xs if x_lo <= x <= x_hi for y in (y_lo, y_hi)]
    edge += [(x, y) for y in grid.ys if y_lo <= y <= y_hi for x in (x_lo, x_hi)]
    targets = sorted(set(free_points(edge, workspace, obstacles)))
    if not targets or len(targets) > MAX_BOX_TARGETS or not free(origin, workspace, obstacles):
        return None
    if as_arrays(grid, 1):
        from .field import Fields, WindowTooLarge

        with contextlib.suppress(WindowTooLarge):
            field = Fields(grid).settle({grid.cell(origin): 0.0}, [grid.cell(t) for t in targets], nearest=True)
            nearest = min(field.at(*grid.cell(t)) for t in targets)
            return nearest if math.isfinite(nearest) else None
    found = grid.search({origin: 0.0}, targets, toward=box)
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
    """Least total length of visiting one candidate of every stage in order, starting at ``start``: on a
    large grid of rectangles one distance field per stage over a window of arrays (field.py), else
    ``chain_path``'s."""
    if metric == "manhattan" and not any(isinstance(o, ConvexPolygon) for o in obstacles):
        origin = as_point(start)
        layers = [[c for c in map(as_point, stage) if free(c, workspace, obstacles)] for stage in stages]
        grid = HananGrid([origin, *(c for layer in layers for c in layer)], workspace, obstacles)
        if as_arrays(grid, len(layers) * max(map(len, layers), default=1)) and free(origin, workspace, obstacles):
            from .field import WindowTooLarge, chain_on_windows

            with contextlib.suppress(WindowTooLarge):
                return chain_on_windows(grid, origin, layers)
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
    origin = as_point(start)
    if not free(origin, workspace, obstacles):
        return None
    layers = [[(i, c) for i, c in enumerate(map(as_point, stage)) if free(c, workspace, obstacles)] for stage in stages]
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
    is one multi-source ``steps.fewest_steps``. None if ``start`` is not free or a stage is unreachable.
    """
    origin = as_point(start)
    if not free(origin, workspace, obstacles):
        return None
    layers = [[(i, c) for i, c in enumerate(map(as_point, stage)) if free(c, workspace, obstacles)] for stage in stages]
    grid = HananGrid([origin, *(c for layer in layers for _, c in layer)], workspace, obstacles)
    searches = len(layers) * max(map(len, layers), default=1)  # each scans its layer's targets (as_arrays)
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
                enough[c] = min(enough.get(c, FAR), steps - after[s])
        found = fewest_steps(grid, sources, [c for _, c in layer], enough, searches=searches)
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
    grid for all of them and one search from each (for orders over a few task poses, oracle/tours.py; the
    legs of a fleet, oracle/legs.py), over a window of arrays on a large grid (field.py)."""
    nodes = list(dict.fromkeys(as_point(p) for p in points if free(p, workspace, obstacles)))
    grid = HananGrid(nodes, workspace, obstacles)
    if as_arrays(grid, ALL_OVER * len(nodes)):
        from .field import WindowTooLarge, table_on_windows

        with contextlib.suppress(WindowTooLarge):
            return table_on_windows(grid, nodes)
    return {p: {q: found[0] for q, found in grid.search({p: 0.0}, nodes, guided=False).items()} for p in nodes}


class Graph(Protocol):
    def search(self, sources: dict[Pt, float], targets: Sequence[Pt]) -> dict[Pt, tuple[float, list[Pt]]]:
        """Each reachable target's least ``cost of a source + distance from it``, with the node path
        from that source; unreachable targets are left out."""
        ...


GraphBuilder = Callable[[Sequence[Pt], Rect, Sequence[Rect]], Graph]


def _manhattan(p: Pt, q: Pt) -> float:
    return abs(q[0] - p[0]) + abs(q[1] - p[1])


_METRICS: dict[str, tuple[GraphBuilder, Callable[[Pt, Pt], float]]] = {
    "manhattan": (HananGrid, _manhattan),
    "euclidean": (VisibilityGraph, math.dist),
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
        return functools.partial(VisibilityGraph, length=_manhattan), _manhattan
    return found


def _shortest_path(start: Pt, goal: Pt, workspace: Rect, obstacles: Sequence[Rect], metric: str) -> Path | None:
    build_graph, distance = _metric(metric, obstacles)
    start, goal = as_point(start), as_point(goal)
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
