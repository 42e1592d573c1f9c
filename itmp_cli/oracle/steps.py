"""Among the shortest Manhattan paths on the Hanan grid, one with the fewest side-rule steps.

Exact (docs/encoding.md, "Fewest steps among the shortest paths"): the distance field of the sources,
the grid edges it grows along (tight), and a breadth-first search over steps whose levels are sweeps.
"""

from __future__ import annotations

import contextlib
import heapq
import math
from bisect import insort
from collections.abc import Callable, Sequence

from ..world import Pt
from .hanan import HananGrid, as_arrays, distance_to_nearest

FAR = 1 << 30
"""A number of steps no path needs."""

_ORIENT = {(1, 1): 1, (1, -1): 2, (-1, 1): 3, (-1, -1): 4}


def fewest_steps(
    grid: HananGrid,
    sources: dict[Pt, tuple[float, int]],
    targets: Sequence[Pt],
    enough: dict[Pt, int] | None = None,
    searches: int = 1,
) -> dict[Pt, tuple[float, int, list[Pt]]]:
    """For each target reached from a source by at least one step, the least (cost, steps) in that order
    and the ends of the steps, from the source to the target.

    A source is a (cost, steps) pair; a path from it adds its length to the cost and its number of
    steps to the steps. A step is a straight segment between two grid nodes whose bounding box meets no
    obstacle's interior (the side rule of docs/encoding.md). ``enough[t]``: a number of steps at which a
    path to ``t`` is of no more interest (the search stops looking for one there). ``searches``: how
    many searches of this grid the caller makes, which decides between the A* and arrays (``as_arrays``).

    Exact (docs/encoding.md, "Fewest steps among the shortest paths"): the distance field ``d`` of the
    sources over the grid is exact; a path of steps is shortest iff every step is *tight*,
    ``d(q) = d(p) + |pq|``, and a step p -> q is tight and free iff every cell of its box is free with
    ``d`` growing along every grid edge of the box in the step's direction (or, for a step along a grid
    line, along every edge of it). The fewest tight steps are a breadth-first search whose levels are
    found by sweeps.
    """
    xs, ys = grid.xs, grid.ys
    n_y = len(ys)
    goals, start = _nodes(grid, sources, targets)
    if not goals or not start:
        return {}
    inf = math.inf
    scale = max(abs(xs[0]), abs(xs[-1]), abs(ys[0]), abs(ys[-1]), xs[-1] - xs[0] + ys[-1] - ys[0])
    eps = 1e-9 * (1.0 + scale + max(cost for cost, _ in start.values()))
    costs = {k: cost for k, (cost, _) in start.items()}
    dist, east, north, orient = _shortest_path_edges(grid, costs, list(goals), eps, as_arrays(grid, searches))
    cells: dict[int, list[tuple[int, int]]] = {}
    for k, code in orient.items():
        cells.setdefault(code, []).append(divmod(k, n_y))
    sweeps = [_Sweep(grid, cells[code], code) for code in sorted(cells)]

    def one_step(frontier: list[int], label: dict[int, int], level: int) -> list[tuple[int, int]]:
        reached: list[tuple[int, int]] = []
        _walk(frontier, east, north, n_y, reached, label, level)  # first: among equals, a node keeps a step along a line
        for sweep in sweeps:
            sweep.run(frontier, reached)
        return reached

    caps = {k: min((enough or {}).get(t, FAR) for t in ts) for k, ts in goals.items()}
    pending: dict[int, list[int]] = {}
    for k, (cost, steps) in start.items():
        if cost <= dist.get(k, inf) + eps:  # a source dearer than the field starts no shortest path
            pending.setdefault(steps, []).append(k)
    if not pending:
        return {}
    hits, pred = _breadth_first(pending, goals, caps, dist, one_step)
    found: dict[Pt, tuple[float, int, list[Pt]]] = {}
    for g, (steps, source) in hits.items():
        nodes = [g, source]
        while nodes[-1] in pred:
            nodes.append(pred[nodes[-1]])
        points = [(xs[k // n_y], ys[k % n_y]) for k in reversed(nodes)]
        for t in goals[g]:
            found[t] = (dist[g], steps, points)
    return found


def _nodes(
    grid: HananGrid, sources: dict[Pt, tuple[float, int]], targets: Sequence[Pt]
) -> tuple[dict[int, list[Pt]], dict[int, tuple[float, int]]]:
    """The targets by grid node, and each source node's least (cost, steps)."""
    n_y = len(grid.ys)
    goals: dict[int, list[Pt]] = {}
    for t in targets:
        i, j = grid.cell(t)
        goals.setdefault(i * n_y + j, []).append(t)
    start: dict[int, tuple[float, int]] = {}
    for p, label in sources.items():
        i, j = grid.cell(p)
        k = i * n_y + j
        if k not in start or label < start[k]:
            start[k] = label
    return goals, start


def _breadth_first(
    pending: dict[int, list[int]],
    goals: dict[int, list[Pt]],
    caps: dict[int, int],
    dist: dict[int, float],
    one_step: Callable[[list[int], dict[int, int], int], list[tuple[int, int]]],
) -> tuple[dict[int, tuple[int, int]], dict[int, int]]:
    """The levels of the search over tight steps, from the sources waiting at each number of steps
    (``pending``) until every goal is reached or past its cap: per goal reached, its level and the node
    its last step starts from; per node reached, the node its step starts from."""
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
        reached = one_step(frontier, label, level)
        level += 1
        frontier = []
        for k, source in reached:
            if k in goals and k not in hits:
                hits[k] = (level, source)
            if k not in label:
                label[k] = level
                pred[k] = source
                frontier.append(k)
    return hits, pred


def _shortest_path_edges(
    grid: HananGrid, sources: dict[int, float], goals: list[int], eps: float, arrays: bool
) -> tuple[dict[int, float], dict[int, int], dict[int, int], dict[int, int]]:
    """The distances and the tight edges and cells the search runs over: with ``arrays`` from a window
    held as arrays (field.py, only the nodes of shortest paths to the goals), else, or when no window
    small enough holds the paths, from the A* below (every node it settles)."""
    if arrays:
        from .field import Fields, WindowTooLarge, tight_on_paths

        n_y = len(grid.ys)
        cells = [divmod(g, n_y) for g in goals]
        with contextlib.suppress(WindowTooLarge):
            field = Fields(grid).settle({divmod(k, n_y): cost for k, cost in sources.items()}, cells, strict=True)
            return tight_on_paths(field, cells, eps, _ORIENT, n_y)
    dist = _distance_field(grid, sources, goals, eps)
    return _on_paths(goals, dist, *_tight(grid, dist, eps), len(grid.ys))


def _on_paths(
    goals: list[int], dist: dict[int, float], east: dict[int, int], north: dict[int, int], orient: dict[int, int], n_y: int
) -> tuple[dict[int, float], dict[int, int], dict[int, int], dict[int, int]]:
    """The field and its tight edges and cells kept to the nodes on a shortest path to a goal: those
    from which a goal is reached along tight edges (field.tight_on_paths does the same with arrays;
    leaving the others out changes no answer, docs/encoding.md, "Fewest steps among the shortest paths")."""
    before: dict[int, list[int]] = {}
    for edges, step in ((east, n_y), (north, 1)):
        for k, sign in edges.items():
            nearer, farther = (k, k + step) if sign > 0 else (k + step, k)
            before.setdefault(farther, []).append(nearer)
    on = {g for g in goals if g in dist}
    stack = list(on)
    while stack:
        for k in before.get(stack.pop(), ()):
            if k not in on:
                on.add(k)
                stack.append(k)
    return (
        {k: d for k, d in dist.items() if k in on},
        {k: s for k, s in east.items() if k in on and k + n_y in on},
        {k: s for k, s in north.items() if k in on and k + 1 in on},
        {k: c for k, c in orient.items() if k in on and k + 1 in on and k + n_y in on and k + n_y + 1 in on},
    )


def _distance_field(grid: HananGrid, sources: dict[int, float], goals: list[int], eps: float) -> dict[int, float]:
    """A* from the sources (node -> cost) until every goal is settled and the estimate passes the
    largest goal distance: every node on a shortest path to a goal then has its exact distance.

    Returns the distances of the settled nodes, in the order they were settled."""
    xs, ys = grid.xs, grid.ys
    n_x, n_y = len(xs), len(ys)
    nearest = distance_to_nearest(list(dict.fromkeys((xs[k // n_y], ys[k % n_y]) for k in goals)))
    rows, columns = grid.rows, grid.columns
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


def _tight(grid: HananGrid, dist: dict[int, float], eps: float) -> tuple[dict[int, int], dict[int, int], dict[int, int]]:
    """Which grid edges the distance grows along, and the direction of every cell whose edges all agree.

    ``east[k]`` is +1 when ``d`` grows by the edge's length from node k to its east neighbour, -1 when it
    grows westwards; ``north`` likewise; an edge that is blocked, not settled at both ends, or not tight
    has no entry. ``orient[k]`` is the direction (sx, sy) coded as ``_ORIENT[(sx, sy)]`` of the free cell
    whose lower-left node is k, when its bottom and top edges grow in x-direction sx and its left and
    right edges in y-direction sy.
    """
    xs, ys = grid.xs, grid.ys
    n_x, n_y = len(xs), len(ys)
    rows, columns, strips = grid.rows, grid.columns, grid.strips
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

    def __init__(self, grid: HananGrid, cells: list[tuple[int, int]], code: int):
        """``cells``: the good cells of this direction, as (i, j) of their lower-left node."""
        self.n_y = len(grid.ys)
        sx, sy = next(pair for pair, c in _ORIENT.items() if c == code)
        i_lo, i_hi = min(i for i, _ in cells), max(i for i, _ in cells) + 1
        j_lo, j_hi = min(j for _, j in cells), max(j for _, j in cells) + 1
        self.columns = list(range(i_lo, i_hi + 1)) if sx > 0 else list(range(i_hi, i_lo - 1, -1))
        self.rows = list(range(j_lo, j_hi + 1)) if sy > 0 else list(range(j_hi, j_lo - 1, -1))
        self.column_at = {i: q for q, i in enumerate(self.columns)}
        self.row_at = {j: p for p, j in enumerate(self.rows)}
        self._tops: dict[int, list[int]] = {}
        """Per strip (the index of its lower column): the row position on top of each of its good cells."""
        for i, j in cells:
            self._tops.setdefault(i, []).append(self.row_at[j + 1 if sy > 0 else j])
        self._down: dict[int, list[int]] = {}

    def down(self, q: int) -> list[int]:
        """For the strip between column positions q-1 and q: the good cells directly below each row position."""
        runs = self._down.get(q)
        if runs is None:
            runs = [0] * len(self.rows)
            for p in sorted(self._tops.get(min(self.columns[q - 1], self.columns[q]), ())):
                runs[p] = runs[p - 1] + 1  # the cell below row p is good; runs[p - 1] counts the ones below it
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


def _walk(
    frontier: list[int],
    east: dict[int, int],
    north: dict[int, int],
    n_y: int,
    reached: list[tuple[int, int]],
    label: dict[int, int],
    level: int,
) -> None:
    """The steps along a grid line: from each frontier node as far as the distance keeps growing.

    Edges leaving the grid have no entry in ``east`` or ``north``, so a walk stops at the grid's ends
    (a north edge never wraps into the next column: the top node of a column has none). It also stops
    at a node labelled at an earlier level (``label``): that node's own walk then reached everything
    beyond it, so going on would only repeat what the search has (the node itself is still reported,
    for a goal that was a source and is now reached by a step)."""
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
                if label.get(here, level) < level:
                    break
