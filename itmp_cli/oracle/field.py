"""Exact Manhattan distance fields over a window of the Hanan grid: numpy arrays and scipy's Dijkstra.

The A* of ``hanan.py`` settles one node per turn of a Python loop; at map scale (a thousand lines per
axis, docs/benchmarks.md, "Maps") that is most of a plan's time. Here the grid lines of a rectangle of
the grid (a *window*) become arrays, their free edges a sparse graph, and one call of
``scipy.sparse.csgraph.dijkstra`` (C) gives the distance from a set of sources with their own costs to
every node at once.

A window is enough when it provably holds every shortest path: a path that leaves it visits a grid line
outside, so it is at least ``cost + |s - o| + |o - g|`` long along that axis (plus the other axis' gap),
o being the nearest line outside. Distances at most that bound (fewer, ``strict``: every shortest path
then stays inside) are exact; otherwise the window grows. Windows larger than ``MAX_WINDOW`` nodes are
left to the A*, which holds only what it visits (huge sparse worlds, docs/reliability.md).
"""

from __future__ import annotations

import functools
import math
from bisect import bisect_left, bisect_right
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from ..world import Pt
from .hanan import HananGrid

MAX_WINDOW = 4_000_000
"""The most nodes a window holds as arrays (about 150 MB with its graph); larger ones go to the A*."""
FIRST_MARGIN = 0.25
"""A first window reaches this share of its terminals' span beyond them; each retry doubles it."""


class WindowTooLarge(Exception):
    """The paths asked for need a window of more than MAX_WINDOW nodes: the A* is to search them."""


class Window:
    """The grid lines ``i0..i1`` and ``j0..j1`` (inclusive) of a Hanan grid, as arrays.

    Node ``(a, b)`` of the window is the grid's ``(i0 + a, j0 + b)``; ``across[a, b]`` says whether the
    edge from it to ``(a + 1, b)`` is free, ``along[a, b]`` the edge to ``(a, b + 1)``, ``cells[a, b]``
    the cell between them. Each is one difference array over the obstacles' index ranges
    (``HananGrid.box_ranges``), as the A* reads them: a gap between neighbouring lines lies wholly inside
    an obstacle's span or outside it.
    """

    def __init__(self, grid: HananGrid, i0: int, i1: int, j0: int, j1: int):
        self.i0, self.i1, self.j0, self.j1 = i0, i1, j0, j1
        self.xs = np.asarray(grid.xs[i0 : i1 + 1], dtype=float)
        self.ys = np.asarray(grid.ys[j0 : j1 + 1], dtype=float)
        nx, ny = self.shape = (len(self.xs), len(self.ys))
        self._ranges = grid.box_ranges() - np.array([i0, i0, i0, i0, j0, j0, j0, j0])
        gx0, gx1, lx0, lx1, gy0, gy1, ly0, ly1 = self._ranges.T
        self.across = ~_covered((nx - 1, ny), gx0, gx1, ly0, ly1)
        self.along = ~_covered((nx, ny - 1), lx0, lx1, gy0, gy1)
        self._graph: csr_matrix | None = None

    @functools.cached_property
    def cells(self) -> np.ndarray:
        gx0, gx1, _, _, gy0, gy1, _, _ = self._ranges.T
        return ~_covered((self.shape[0] - 1, self.shape[1] - 1), gx0, gx1, gy0, gy1)

    @property
    def size(self) -> int:
        return self.shape[0] * self.shape[1]

    def local(self, i: int, j: int) -> int:
        """The window's index of the grid node (i, j)."""
        return (i - self.i0) * self.shape[1] + (j - self.j0)

    def graph(self) -> csr_matrix:
        """Every free edge both ways, as a sparse matrix built row by row (each node's neighbours west,
        south, north, east: already sorted), and a last row, empty, for the virtual origin of ``field``."""
        if self._graph is None:
            nx, ny = self.shape
            free = np.zeros((nx, ny, 4), dtype=bool)
            length = np.zeros((nx, ny, 4))
            dx, dy = np.diff(self.xs)[:, None], np.diff(self.ys)[None, :]
            free[1:, :, 0], length[1:, :, 0] = self.across, dx
            free[:, 1:, 1], length[:, 1:, 1] = self.along, dy
            free[:, :-1, 2], length[:, :-1, 2] = self.along, dy
            free[:-1, :, 3], length[:-1, :, 3] = self.across, dx
            node = np.arange(nx * ny, dtype=np.int32).reshape(nx, ny, 1)
            neighbour = node + np.array([-ny, -1, 1, ny], dtype=np.int32)
            indptr = np.zeros(nx * ny + 2, dtype=np.int32)
            np.cumsum(free.sum(axis=2).ravel(), out=indptr[1:-1])
            indptr[-1] = indptr[-2]
            size = nx * ny + 1
            self._graph = csr_matrix((length[free], neighbour[free], indptr), shape=(size, size))
        return self._graph

    def field(self, sources: dict[int, float], limit: float) -> np.ndarray:
        """The least ``cost of a source + distance from it`` at every node (window indices of the sources),
        inf where none is within ``limit``: one Dijkstra from a virtual node joined to each source by an
        edge of the source's cost (scipy keeps an explicit zero as an edge)."""
        base = self.graph()
        starts = sorted(sources)
        indptr = base.indptr.copy()
        indptr[-1] += len(starts)
        graph = csr_matrix(
            (
                np.concatenate([base.data, np.array([sources[k] for k in starts], dtype=float)]),
                np.concatenate([base.indices, np.array(starts, dtype=base.indices.dtype)]),
                indptr,
            ),
            shape=base.shape,
        )
        return dijkstra(graph, directed=True, indices=self.size, limit=limit)[: self.size].reshape(self.shape)


@dataclass(frozen=True)
class Field:
    """A window and the exact distance field over it."""

    window: Window
    distance: np.ndarray
    """Per window node (shape ``window.shape``), inf where unreached."""

    def at(self, i: int, j: int) -> float:
        return float(self.distance[i - self.window.i0, j - self.window.j0])


class Fields:
    """Exact distance fields of one Hanan grid, each over the smallest window tried that proves it; the
    windows built are kept, so legs over the same terminals share them."""

    def __init__(self, grid: HananGrid):
        self.grid = grid
        self._windows: dict[tuple[int, int, int, int], Window] = {}

    def settle(
        self, sources: dict[tuple[int, int], float], goals: Sequence[tuple[int, int]], strict: bool = False, nearest: bool = False
    ) -> Field:
        """The distance field from ``sources`` (grid node -> cost), exact at every goal (``nearest``: at
        the nearest goal only); with ``strict``, every shortest path to a goal lies in the window, so every
        node on one has its exact distance. WindowTooLarge when that takes more than MAX_WINDOW nodes."""
        xs, ys = self.grid.xs, self.grid.ys
        points = [*sources, *goals]
        x_lo, x_hi = min(xs[i] for i, _ in points), max(xs[i] for i, _ in points)
        y_lo, y_hi = min(ys[j] for _, j in points), max(ys[j] for _, j in points)
        margin = FIRST_MARGIN * max(x_hi - x_lo, y_hi - y_lo, (xs[-1] - xs[0] + ys[-1] - ys[0]) / 64)
        tried: tuple[int, int, int, int] | None = None
        while True:
            lines = (
                _first_at_least(xs, x_lo - margin),
                _last_at_most(xs, x_hi + margin),
                _first_at_least(ys, y_lo - margin),
                _last_at_most(ys, y_hi + margin),
            )
            margin *= 2
            if lines == tried:
                continue
            tried = lines
            i0, i1, j0, j1 = lines
            if (i1 - i0 + 1) * (j1 - j0 + 1) > MAX_WINDOW:
                raise WindowTooLarge(f"a window of {i1 - i0 + 1} x {j1 - j0 + 1} lines")
            window = self._window(lines)
            whole = lines == (0, len(xs) - 1, 0, len(ys) - 1)
            outside = _outside_bounds(window, xs, ys, sources, goals)
            limit = math.inf if whole else float(outside.max())
            field = Field(window, window.field({window.local(i, j): c for (i, j), c in sources.items()}, limit))
            if whole:
                return field
            found = np.array([field.at(i, j) for i, j in goals])
            if nearest:
                proven = found.min() <= outside.min()
            else:
                proven = bool(np.all(found < outside if strict else found <= outside))
            if proven:
                return field

    def _window(self, lines: tuple[int, int, int, int]) -> Window:
        window = self._windows.get(lines)
        if window is None:
            window = self._windows[lines] = Window(self.grid, *lines)
        return window


def chain_on_windows(grid: HananGrid, origin: Pt, layers: Sequence[Sequence[Pt]]) -> float | None:
    """geometry.chain_cost's answer: the least length of visiting one point of every layer in order from
    ``origin`` (every point free), one field per layer from the points the layer before reached, with
    their costs; None when a layer is out of reach."""
    fields = Fields(grid)
    reached = {grid.cell(origin): 0.0}
    for layer in layers:
        goals = list(dict.fromkeys(grid.cell(c) for c in layer))
        if not goals:
            return None
        field = fields.settle(reached, goals)
        reached = {g: d for g in goals if math.isfinite(d := field.at(*g))}
        if not reached:
            return None
    return min(reached.values())


def table_on_windows(grid: HananGrid, nodes: Sequence[Pt]) -> dict[Pt, dict[Pt, float]]:
    """geometry.distance_table's answer: from each of ``nodes`` (all free) the distance to each other one
    it reaches; the windows of the searches are alike, so they are built once."""
    fields = Fields(grid)
    cells = [grid.cell(p) for p in nodes]
    table: dict[Pt, dict[Pt, float]] = {}
    for p, cell in zip(nodes, cells):
        field = fields.settle({cell: 0.0}, cells)
        table[p] = {q: d for q, other in zip(nodes, cells) if math.isfinite(d := field.at(*other))}
    return table


def _outside_bounds(
    window: Window,
    xs: Sequence[float],
    ys: Sequence[float],
    sources: dict[tuple[int, int], float],
    goals: Sequence[tuple[int, int]],
) -> np.ndarray:
    """Per goal, the least length of a path from a source (with its cost) that visits a grid line outside
    the window: at least the detour to that line and back along its axis, plus the gap along the other."""
    s = np.array([(xs[i], ys[j], c) for (i, j), c in sources.items()], dtype=float)
    g = np.array([(xs[i], ys[j]) for i, j in goals], dtype=float).reshape(-1, 2)
    gap = np.abs(s[:, 0, None] - g[None, :, 0]), np.abs(s[:, 1, None] - g[None, :, 1])
    best = np.full((len(s), len(g)), math.inf)
    for axis, lines, first, last in ((0, xs, window.i0, window.i1), (1, ys, window.j0, window.j1)):
        for line in (first - 1, last + 1):
            if 0 <= line < len(lines):
                o = lines[line]
                detour = np.abs(s[:, axis, None] - o) + np.abs(g[None, :, axis] - o)
                best = np.minimum(best, s[:, 2, None] + detour + gap[1 - axis])
    return best.min(axis=0)


def _covered(shape: tuple[int, int], r0: np.ndarray, r1: np.ndarray, c0: np.ndarray, c1: np.ndarray) -> np.ndarray:
    """Which entries of an array of ``shape`` lie in some half-open rectangle [r0, r1) × [c0, c1)."""
    rows, cols = shape
    r0, r1, c0, c1 = np.clip(r0, 0, rows), np.clip(r1, 0, rows), np.clip(c0, 0, cols), np.clip(c1, 0, cols)
    keep = (r0 < r1) & (c0 < c1)
    r0, r1, c0, c1 = r0[keep], r1[keep], c0[keep], c1[keep]
    corners = np.zeros((rows + 1, cols + 1), dtype=np.int32)
    np.add.at(corners, (r0, c0), 1)
    np.add.at(corners, (r0, c1), -1)
    np.add.at(corners, (r1, c0), -1)
    np.add.at(corners, (r1, c1), 1)
    return corners.cumsum(axis=0).cumsum(axis=1)[:rows, :cols] > 0


def _first_at_least(lines: Sequence[float], value: float) -> int:
    return min(bisect_left(lines, value), len(lines) - 1)


def _last_at_most(lines: Sequence[float], value: float) -> int:
    return max(bisect_right(lines, value) - 1, 0)


def tight_on_paths(
    field: Field, goals: Sequence[tuple[int, int]], eps: float, codes: dict[tuple[int, int], int], n_y: int
) -> tuple[dict[int, float], dict[int, int], dict[int, int], dict[int, int]]:
    """What steps.py searches over, on the nodes of the shortest paths to the goals only: their
    distances, the tight edges among them (+1 where ``d`` grows by the edge's length eastwards or
    northwards, -1 the other way) and the direction code of every cell whose four edges agree (``codes``
    of (sx, sy)); keys are grid node numbers ``i * n_y + j``, as steps._tight gives them.

    A node lies on a shortest path to a goal iff a goal is reached from it along tight edges, a
    breadth-first search backwards from the goals (scipy). Nodes on no such path never start or
    continue a step that reaches a goal (steps.py), so leaving them out changes no answer."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import breadth_first_order

    window, d = field.window, field.distance
    nx, ny = window.shape
    reached = np.isfinite(d)
    with np.errstate(invalid="ignore"):
        east = _tight_signs(d[1:] - d[:-1], np.diff(window.xs)[:, None], window.across & reached[1:] & reached[:-1], eps)
        north = _tight_signs(
            d[:, 1:] - d[:, :-1], np.diff(window.ys)[None, :], window.along & reached[:, 1:] & reached[:, :-1], eps
        )
    index = np.arange(nx * ny, dtype=np.int32).reshape(nx, ny)
    lower = np.concatenate([index[:-1][east != 0], index[:, :-1][north != 0]])
    upper = np.concatenate([index[1:][east != 0], index[:, 1:][north != 0]])
    rising = np.concatenate([east[east != 0], north[north != 0]]) > 0
    nearer, farther = np.where(rising, lower, upper), np.where(rising, upper, lower)
    starts = np.array(sorted({window.local(i, j) for i, j in goals if reached[i - window.i0, j - window.j0]}), dtype=np.int32)
    origin = nx * ny
    backwards = csr_matrix(
        (
            np.ones(len(farther) + len(starts)),
            (np.concatenate([farther, np.full(len(starts), origin)]), np.concatenate([nearer, starts])),
        ),
        shape=(origin + 1, origin + 1),
    )
    on = np.zeros(origin + 1, dtype=bool)
    on[breadth_first_order(backwards, origin, directed=True, return_predecessors=False)] = True
    on = on[:origin].reshape(nx, ny)
    east[~(on[1:] & on[:-1])] = 0
    north[~(on[:, 1:] & on[:, :-1])] = 0
    sx, sy = east[:, :-1], north[:-1, :]
    agree = (sx != 0) & (sy != 0) & (east[:, 1:] == sx) & (north[1:, :] == sy) & window.cells
    orient = np.zeros(sx.shape, dtype=np.int8)
    for (x_sign, y_sign), code in codes.items():
        orient[agree & (sx == x_sign) & (sy == y_sign)] = code

    def keyed(mask: np.ndarray, values: np.ndarray) -> dict:
        a, b = np.nonzero(mask)
        return dict(zip(((a + window.i0) * n_y + (b + window.j0)).tolist(), values[mask].tolist()))

    return keyed(on, d), keyed(east != 0, east), keyed(north != 0, north), keyed(orient != 0, orient)


def _tight_signs(grow: np.ndarray, length: np.ndarray, usable: np.ndarray, eps: float) -> np.ndarray:
    """+1 where ``d`` grows by the edge's length along the axis, -1 where it falls by it, else 0 (the
    rising test first, as steps._tight reads it)."""
    signs = np.zeros(grow.shape, dtype=np.int8)
    signs[usable & (np.abs(grow + length) <= eps)] = -1
    signs[usable & (np.abs(grow - length) <= eps)] = 1
    return signs
