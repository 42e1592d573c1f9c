"""The Hanan grid among axis-aligned rectangles, and its A*: the exact Manhattan shortest paths.

The grid is never built as a whole (it has O(n²) nodes for n obstacles, of which A* visits few); the
fewest side-rule steps among its shortest paths are ``steps.py``'s.
"""

from __future__ import annotations

import functools
import heapq
import math
import sys
from bisect import bisect_left, bisect_right
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from ..world import Pt, Rect
from .plane import Box, boxes_meeting

if TYPE_CHECKING:
    import numpy as np

ARRAYS_FROM = 2_000_000
"""Grid nodes times the weight of the searches (``as_arrays``) from which a computation searches windows
as arrays (field.py: numpy and scipy, whose loading costs about what the A* spends on that much work);
below, the A* here, which loads nothing (docs/benchmarks.md, "Maps", has the measurements)."""
ARRAYS_LOADED_FROM = 5_000
"""Grid nodes from which the arrays are used once scipy is loaded anyway."""


def as_arrays(grid: HananGrid, searches: int) -> bool:
    """Whether a computation of ``searches`` searches of ``grid`` goes to field.py's arrays. A caller
    counts a search by what it costs the A*: once per target its estimate scans, more for a search that
    settles the whole grid."""
    loaded = "scipy.sparse.csgraph" in sys.modules
    return grid.size * searches >= ARRAYS_FROM or (loaded and grid.size >= ARRAYS_LOADED_FROM)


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
    The searches keep their labels in dicts of the nodes they reach. Large grids are searched over
    windows held as arrays instead (field.py), which read the obstacles' index ranges (``box_ranges``).
    """

    def __init__(self, terminals: Sequence[Pt], workspace: Rect, obstacles: Sequence[Rect]):
        self.boxes = boxes = boxes_meeting(workspace, obstacles)
        self.xs = _grid_lines(workspace.x.lo, workspace.x.hi, [p[0] for p in terminals], [c for b in boxes for c in b[:2]])
        self.ys = _grid_lines(workspace.y.lo, workspace.y.hi, [p[1] for p in terminals], [c for b in boxes for c in b[2:]])

    @property
    def size(self) -> int:
        """The number of grid nodes, free or not."""
        return len(self.xs) * len(self.ys)

    @functools.cached_property
    def _blocked(self) -> tuple[_Blocked, _Blocked, _Blocked]:
        """Blocked gaps of the row y = ys[j] (indices into xs), of the column x = xs[i], and blocked cells
        of the strip between xs[i] and xs[i+1] (indices into ys); built when the A* first needs them."""
        xs, ys = self.xs, self.ys
        rows, columns, strips = _Blocked(), _Blocked(), _Blocked()
        for x_lo, x_hi, y_lo, y_hi in self.boxes:
            x_gaps, y_gaps = _gaps_inside(xs, x_lo, x_hi), _gaps_inside(ys, y_lo, y_hi)
            if x_gaps and y_gaps:
                rows.add(_lines_strictly_inside(ys, y_lo, y_hi), x_gaps)
                columns.add(_lines_strictly_inside(xs, x_lo, x_hi), y_gaps)
                strips.add(x_gaps, y_gaps)
        return rows, columns, strips

    @property
    def rows(self) -> _Blocked:
        return self._blocked[0]

    @property
    def columns(self) -> _Blocked:
        return self._blocked[1]

    @property
    def strips(self) -> _Blocked:
        return self._blocked[2]

    def box_ranges(self) -> np.ndarray:
        """The obstacles as index ranges, one row each, as ``_blocked`` reads them: the x gaps inside,
        the x lines strictly inside, the y gaps, the y lines (half-open pairs; int64, shape (n, 8))."""
        import numpy as np  # only the arrays of field.py need it: kept off the start-up path

        boxes = np.array(self.boxes, dtype=float).reshape(-1, 4)
        xs, ys = np.array(self.xs), np.array(self.ys)
        ranges = np.stack(
            [
                np.searchsorted(xs, boxes[:, 0], "left"),
                np.searchsorted(xs, boxes[:, 1], "right") - 1,
                np.searchsorted(xs, boxes[:, 0], "right"),
                np.searchsorted(xs, boxes[:, 1], "left"),
                np.searchsorted(ys, boxes[:, 2], "left"),
                np.searchsorted(ys, boxes[:, 3], "right") - 1,
                np.searchsorted(ys, boxes[:, 2], "right"),
                np.searchsorted(ys, boxes[:, 3], "left"),
            ],
            axis=1,
        ).astype(np.int64)
        return ranges[(ranges[:, 0] < ranges[:, 1]) & (ranges[:, 4] < ranges[:, 5])]

    def cell(self, p: Pt) -> tuple[int, int]:
        """The grid indices of a terminal (every terminal lies on a grid line of each axis)."""
        return bisect_left(self.xs, p[0]), bisect_left(self.ys, p[1])

    def search(
        self, sources: dict[Pt, float], targets: Sequence[Pt], toward: Box | None = None, guided: bool = True
    ) -> dict[Pt, tuple[float, list[Pt]]]:
        """A* from all sources at once for the shortest path with the fewest bends, until every target is
        settled or nothing is left to reach; with ``toward``, a box whose boundary holds the targets, only
        until the nearest target is settled (the estimate is then the distance to the box). Without
        ``guided``, no estimate (Dijkstra): for targets all over the grid, where a minimum over them at
        every push costs more than it saves.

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
        nearest = (
            distance_to_nearest(list(dict.fromkeys((xs[i], ys[j]) for i, j in goal_cells))) if toward is None else _to_box(toward)
        )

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
                if toward is not None:
                    break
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


def _to_box(box: Box) -> Callable[[float, float], float]:
    """The L1 distance from (x, y) to the box: a consistent estimate, 0 on the box's boundary."""
    x_lo, x_hi, y_lo, y_hi = box
    return lambda x, y: max(0.0, x_lo - x, x - x_hi) + max(0.0, y_lo - y, y - y_hi)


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
