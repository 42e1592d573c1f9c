"""The numbers of docs/maps.md: rectangles against the exact minimum on small maps, and import times.

Run from a checkout: ``python tests/maps/measure.py`` (a minute or two; it writes its maps to a
temporary folder). The exact minimum is an integer program: one binary per all-occupied rectangle,
every occupied cell covered exactly once, as few rectangles as possible (CBC through PuLP).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from floorplan import floorplan, write_map  # noqa: E402

from itmp_cli.maps import ImportOptions, import_map  # noqa: E402
from itmp_cli.maps.rectangles import partition  # noqa: E402


def minimum_partition(mask: np.ndarray) -> int:
    import pulp

    rows, cols = mask.shape
    candidates = []
    for r0 in range(rows):
        for c0 in range(cols):
            if not mask[r0, c0]:
                continue
            width = cols - c0
            for r1 in range(r0, rows):
                run = mask[r1, c0 : c0 + width]
                width = int(np.argmin(run)) if not run.all() else width
                if width == 0:
                    break
                candidates += [(r0, r1 + 1, c0, c0 + w) for w in range(1, width + 1)]
    problem = pulp.LpProblem("partition", pulp.LpMinimize)
    x = [pulp.LpVariable(f"x{i}", cat="Binary") for i in range(len(candidates))]
    problem += pulp.lpSum(x)
    cover: dict[tuple[int, int], list] = {}
    for var, (r0, r1, c0, c1) in zip(x, candidates):
        for r in range(r0, r1):
            for c in range(c0, c1):
                cover.setdefault((r, c), []).append(var)
    for cell_vars in cover.values():
        problem += pulp.lpSum(cell_vars) == 1
    problem.solve(pulp.PULP_CBC_CMD(msg=0))
    return round(pulp.value(problem.objective))


def small_maps() -> list[tuple[str, np.ndarray]]:
    rng = np.random.default_rng(1)
    maps = []
    for n in range(4):
        mask = np.zeros((16, 16), dtype=bool)
        for _ in range(8):
            r, c = rng.integers(0, 14), rng.integers(0, 14)
            mask[r : r + rng.integers(1, 6), c : c + rng.integers(1, 6)] = True
        maps.append((f"clutter 16x16 #{n}", mask))
    floor = floorplan(160, 200, seed=3) != 254
    for n, (r, c) in enumerate([(0, 0), (5, 40), (50, 20), (60, 90)]):
        maps.append((f"floor crop 24x24 #{n}", floor[r : r + 24, c : c + 24]))
    return maps


def main() -> None:
    print("| map | occupied cells | itmp import-map | exact minimum |")
    print("|---|---|---|---|")
    for name, mask in small_maps():
        print(f"| {name} | {int(mask.sum())} | {len(partition(mask))} | {minimum_partition(mask)} |")
    print()
    print("| map | cells | obstacles | import (load, classify, partition, write the text) |")
    print("|---|---|---|---|")
    with tempfile.TemporaryDirectory() as folder:
        for rows, cols in [(560, 640), (2000, 2000)]:
            path = write_map(Path(folder), floorplan(rows, cols), name=f"floor{rows}")
            best = float("inf")
            for _ in range(3):
                started = time.perf_counter()
                done = import_map(path, ImportOptions())
                best = min(best, time.perf_counter() - started)
            print(f"| floor plan {cols} x {rows} | {rows * cols:,} | {done.obstacles} | {best:.2f} s |")


if __name__ == "__main__":
    main()
