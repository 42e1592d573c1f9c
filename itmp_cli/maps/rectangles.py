"""Occupied cells as few disjoint axis-aligned rectangles, and the specks a map is better without.

A row's occupied cells fall into maximal runs; a run that repeats the run of the row below (same
columns) extends that run's rectangle, any other starts a new one. This is done once along rows and
once along columns, and the partition with fewer rectangles is kept. Everything but the speck filter
is vectorised with numpy (docs/maps.md has the counts against the exact minimum, and the times).
"""

from __future__ import annotations

import numpy as np

Rectangles = np.ndarray
"""int64 array of shape (n, 4): row_lo, row_hi, col_lo, col_hi, half-open cell ranges."""


def runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(row, first column, column after the last) of every maximal run of True cells, row by row."""
    padded = np.zeros((mask.shape[0], mask.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    step = np.diff(padded, axis=1)
    rows, starts = np.nonzero(step == 1)
    _, ends = np.nonzero(step == -1)  # row-major order: a row's starts and ends alternate, so they pair up
    return rows.astype(np.int64), starts.astype(np.int64), ends.astype(np.int64)


def _stacked(mask: np.ndarray) -> Rectangles:
    """Rectangles from runs: equal runs in consecutive rows are one rectangle."""
    rows, starts, ends = runs(mask)
    if rows.size == 0:
        return np.zeros((0, 4), dtype=np.int64)
    key = starts * (mask.shape[1] + 1) + ends
    order = np.lexsort((rows, key))  # by columns, then by row
    key, rows, starts, ends = key[order], rows[order], starts[order], ends[order]
    first = np.ones(rows.size, dtype=bool)
    first[1:] = (key[1:] != key[:-1]) | (rows[1:] != rows[:-1] + 1)
    heads = np.flatnonzero(first)
    tails = np.append(heads[1:], rows.size) - 1
    return np.stack([rows[heads], rows[tails] + 1, starts[heads], ends[heads]], axis=1)


def partition(mask: np.ndarray) -> Rectangles:
    """Disjoint rectangles whose union is exactly the True cells, sorted by (row_lo, col_lo)."""
    mask = np.asarray(mask, dtype=bool)
    by_rows = _stacked(mask)
    by_columns = _stacked(mask.T)[:, [2, 3, 0, 1]]
    best = by_columns if len(by_columns) < len(by_rows) else by_rows
    return best[np.lexsort((best[:, 2], best[:, 0]))]


def drop_specks(mask: np.ndarray, min_cells: float) -> np.ndarray:
    """The mask without its 4-connected components of fewer than ``min_cells`` cells.

    Components are found by union-find over runs (two runs in adjacent rows that share a column touch):
    one pass over the runs, which are far fewer than the cells."""
    rows, starts, ends = runs(mask)
    parent = np.arange(rows.size)

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    bounds = np.searchsorted(rows, np.arange(mask.shape[0] + 1))
    for r in range(mask.shape[0] - 1):
        i, i_end, j, j_end = bounds[r], bounds[r + 1], bounds[r + 1], bounds[r + 2]
        while i < i_end and j < j_end:
            if starts[i] < ends[j] and starts[j] < ends[i]:
                a, b = root(i), root(j)
                if a != b:
                    parent[max(a, b)] = min(a, b)
            if ends[i] < ends[j]:
                i += 1
            else:
                j += 1
    roots = np.array([root(i) for i in range(rows.size)], dtype=np.int64)
    area = np.bincount(roots, weights=ends - starts, minlength=rows.size)
    drop = area[roots] < min_cells
    out = np.array(mask, dtype=bool)
    for r, s, e in zip(rows[drop], starts[drop], ends[drop]):  # specks are few: clear them run by run
        out[r, s:e] = False
    return out
