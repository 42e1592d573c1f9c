"""The Hanan grid among axis-aligned rectangles, and its A*: the exact Manhattan shortest paths.

The grid is never built as a whole (it has O(n²) nodes for n obstacles, of which A* visits few); the
fewest side-rule steps among its shortest paths are ``steps.py``'s.
"""

from __future__ import annotations

import heapq
import math
from bisect import bisect_left, bisect_right
from collections.abc import Callable, Sequence

from ..world import Pt, Rect
from .plane import boxes_meeting


class HananGrid:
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
        boxes = boxes_meeting(workspace, obstacles)
        self.xs = xs = _grid_lines(workspace.x.lo, workspace.x.hi, [p[0] for p in terminals], [c for b in boxes for c in b[:2]])
        self.ys = ys = _grid_lines(workspace.y.lo, workspace.y.hi, [p[1] for p in terminals], [c for b in boxes for c in b[2:]])
        self.rows, self.columns, self.strips = _Blocked(), _Blocked(), _Blocked()
        """Blocked gaps of the row y = ys[j] (indices into xs), of the column x = xs[i], and blocked cells
        of the strip between xs[i] and xs[i+1] (indices into ys)."""
        for x_lo, x_hi, y_lo, y_hi in boxes:
            x_gaps, y_gaps = _gaps_inside(xs, x_lo, x_hi), _gaps_inside(ys, y_lo, y_hi)
            if x_gaps and y_gaps:
                self.rows.add(_lines_strictly_inside(ys, y_lo, y_hi), x_gaps)
                self.columns.add(_lines_strictly_inside(xs, x_lo, x_hi), y_gaps)
                self.strips.add(x_gaps, y_gaps)

    def cell(self, p: Pt) -> tuple[int, int]:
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
        goal_cells = [self.cell(t) for t in targets]
        nearest = distance_to_nearest(list(dict.fromkeys((xs[i], ys[j]) for i, j in goal_cells)))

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
            push((*self.cell((sx, sy)), _NO_AXIS), cost, 0, None)
        settled: set[State] = set()
        reached: dict[tuple[int, int], State] = {}
        left = set(goal_cells)
        rows, columns = self.rows, self.columns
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


def distance_to_nearest(points: list[Pt]) -> Callable[[float, float], float]:
    """The L1 distance from (x, y) to the nearest of ``points``: the searches' heuristic."""
    if len(points) == 1:
        ((gx, gy),) = points
        return lambda x, y: abs(x - gx) + abs(y - gy)
    return lambda x, y: min(abs(x - gx) + abs(y - gy) for gx, gy in points)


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
