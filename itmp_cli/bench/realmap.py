"""The ``realmap`` family: floor plans at a map's resolution, as `itmp import-map` makes of a building.

A floor is offices (rooms off a corridor, jagged walls with doors, desks) beside a warehouse (rows of
rack bays with aisles), strewn with scan-noise specks until it has exactly the number of rectangles
asked for. Everything lies on the 50 mm lattice of a 0.05 m map (the world is in mm), walls are broken
into pieces of uneven thickness as a SLAM scan leaves them, and the floor's area grows with the count
(about ``CELLS_PER_RECTANGLE`` cells each, as on the maps that ship with nav2).

Every placement keeps the floor connected by construction: doors and aisles are wider than the robot,
and a desk or a speck is put only where the square of ``CLEAR_AROUND`` cells around it is empty, so the
ring left around it after inflation is free (tests/bench/test_scenarios.py checks every pose is reached).
"""

from __future__ import annotations

import math
import random
from typing import Any

import numpy as np

from ..errors import InputError

CELL = 50
"""The map's resolution (mm per cell): 0.05 m, as nav2's and TurtleBot3's maps."""
CELLS_PER_RECTANGLE = 400
"""Floor area per rectangle, in cells."""
ROBOT_SIZE = 400
CLEAR_AROUND = 12
"""Free cells on every side of a desk or a speck (600 mm): more than twice the clearance of 200 mm."""
CLEAR_POSE = 16
"""Free cells on every side of a task's point, so that all four approach poses of an object are free."""
ROOM = (100, 80)
"""An office's width and depth in cells (5 m × 4 m)."""
CORRIDOR = 40
DOOR = 20
AISLE = 56
BAY = (24, 56)
"""The range of a rack bay's length in cells."""
RACK_DEPTH = (17, 20)
WALL = (2, 3)
"""The range of a wall piece's thickness in cells: a scanned wall is uneven."""
PIECE = (8, 40)
"""The range of a wall piece's length in cells."""
SEED = 20_250_311

MISSIONS = ("goto", "pickdrop", "two", "three", "any")
"""Mission of each last digit of the size: go to a place; one pick-and-drop then home; two, then
three in order then home; three visits in any order."""

Box = tuple[int, int, int, int]
"""col_lo, col_hi, row_lo, row_hi in cells, half-open."""


class _Floor:
    """The rectangles placed so far and the cells they cover (a mask, for the free-space tests)."""

    def __init__(self, width: int, height: int, rng: random.Random):
        self.width, self.height, self.rng = width, height, rng
        self.boxes: list[Box] = []
        self.covered = np.zeros((height, width), dtype=bool)
        self.reserved = np.zeros((height, width), dtype=bool)
        """Cells around the task points: no speck or desk goes there."""

    def add(self, box: Box) -> None:
        c0, c1, r0, r1 = box
        c0, c1, r0, r1 = max(c0, 0), min(c1, self.width), max(r0, 0), min(r1, self.height)
        if c0 < c1 and r0 < r1:
            self.boxes.append((c0, c1, r0, r1))
            self.covered[r0:r1, c0:c1] = True

    def wall(self, start: int, stop: int, at: int, horizontal: bool) -> None:
        """A wall along one axis from ``start`` to ``stop`` at ``at``, in pieces of uneven thickness."""
        here = start
        while here < stop:
            length = min(self.rng.randint(*PIECE), stop - here)
            thick = self.rng.randint(*WALL)
            low = at - self.rng.randint(0, 1)
            self.add((here, here + length, low, low + thick) if horizontal else (low, low + thick, here, here + length))
            here += length

    def wall_with_doors(self, start: int, stop: int, at: int, horizontal: bool, doors: list[int]) -> None:
        """A wall with a door of ``DOOR`` cells starting at each of ``doors``."""
        here = start
        for door in sorted(doors):
            self.wall(here, door, at, horizontal)
            here = door + DOOR
        self.wall(here, stop, at, horizontal)

    def clear(self, col: int, row: int, around: int, width: int = 1, height: int = 1) -> bool:
        """Whether the cells within ``around`` of the box at (col, row) are free and not reserved."""
        c0, c1, r0, r1 = col - around, col + width + around, row - around, row + height + around
        if c0 < 0 or r0 < 0 or c1 > self.width or r1 > self.height:
            return False
        return not (self.covered[r0:r1, c0:c1].any() or self.reserved[r0:r1, c0:c1].any())


def realmap(size: int) -> dict[str, Any]:
    """The floor of ``size // 10 * 10`` rectangles and the mission of the last digit (``MISSIONS``), as
    the scenario's parts: ``{"name", "mission", "world"}``."""
    count, kind = divmod(size, 10)
    count *= 10
    if count < 100 or kind >= len(MISSIONS):
        raise InputError(
            f"realmap needs a size of at least 100 rectangles, in tens, plus a mission digit 0..{len(MISSIONS) - 1}"
            f" ({', '.join(f'{i} {m}' for i, m in enumerate(MISSIONS))}), got {size}"
        )
    rng = random.Random(SEED + count)
    height = max(int(math.sqrt(CELLS_PER_RECTANGLE * count / 1.5)), 2 * ROOM[1] + CORRIDOR + 8)
    width = max(int(CELLS_PER_RECTANGLE * count / height), 3 * ROOM[0])
    floor = _Floor(width, height, rng)
    split, corridors = _offices(floor, int(width * 0.4))
    _warehouse(floor, split, corridors)
    points = _task_points(floor, split, random.Random(SEED + count + 1))
    for col, row in points.values():
        floor.reserved[row - CLEAR_POSE : row + CLEAR_POSE, col - CLEAR_POSE : col + CLEAR_POSE] = True
    _desks(floor, split)
    if len(floor.boxes) > count:
        raise InputError(f"realmap's floor for {count} rectangles has {len(floor.boxes)} without noise")
    _specks(floor, count)
    return {
        "name": f"realmap-{count}-{MISSIONS[kind]}",
        "mission": _mission(MISSIONS[kind]),
        "world": _world(floor, points),
    }


def _offices(floor: _Floor, right: int) -> tuple[int, list[int]]:
    """The outer wall, a corridor down the west side, and bands of rooms above and below an east-west
    corridor up to column ``right``; returns the column where the warehouse starts and the first row
    of each east-west corridor (the warehouse's cross-aisles continue them)."""
    w, h = floor.width, floor.height
    floor.wall(0, w, 0, True)
    floor.wall(0, w, h - 3, True)
    floor.wall(3, h - 3, 0, False)
    floor.wall(3, h - 3, w - 3, False)
    unit = 2 * ROOM[1] + CORRIDOR
    bands = max(1, (h - 6) // unit)
    west = 3 + CORRIDOR
    rooms = max(1, (right - west - 3) // ROOM[0])
    edge = west + 3 + rooms * ROOM[0]
    corridors = []
    for u in range(bands):
        base = 3 + u * unit
        top = h - 3 if u == bands - 1 else base + unit
        below = base + ROOM[1]
        above = below + CORRIDOR
        corridors.append(below + 3)
        if u:
            floor.wall(west + 3, edge, base, True)
        for i in range(rooms):
            left = west + 3 + i * ROOM[0]
            for at in (below, above):
                floor.wall_with_doors(left, left + ROOM[0], at, True, [left + floor.rng.randint(8, ROOM[0] - DOOR - 8)])
            if i:
                floor.wall(base + 3, below, left, False)
                floor.wall(above + 3, top, left, False)
    floor.wall_with_doors(3, h - 3, west, False, [c + 4 for c in corridors])
    floor.wall_with_doors(3, h - 3, edge, False, [c + 4 for c in corridors])
    return edge + 3, corridors


def _warehouse(floor: _Floor, left: int, corridors: list[int]) -> None:
    """Double rows of rack bays running along y, with aisles between them and cross-aisles at both
    ends and in line with each office corridor."""
    h = floor.height
    gaps = sorted([(3, 3 + AISLE), (h - 3 - AISLE, h - 3), *((c - 8, c + CORRIDOR) for c in corridors)])
    runs = [(a_hi, b_lo) for (_, a_hi), (b_lo, _) in zip(gaps, gaps[1:]) if b_lo - a_hi >= BAY[0]]
    col = left + AISLE
    while col + 2 * RACK_DEPTH[1] + AISLE <= floor.width - 3:
        for side in (col, col + RACK_DEPTH[1]):
            for lo, hi in runs:
                row = lo
                while row < hi:
                    length = min(floor.rng.randint(*BAY), hi - row)
                    depth = floor.rng.randint(*RACK_DEPTH)
                    c0 = side + RACK_DEPTH[1] - depth if side == col else side
                    floor.add((c0, c0 + depth, row, row + length))
                    row += length
        col += 2 * RACK_DEPTH[1] + AISLE


def _desks(floor: _Floor, right: int) -> None:
    """A few desks (1.6 m × 0.8 m) in the offices, each where the floor around it is empty."""
    for _ in range(right * floor.height // 3000):
        w, d = (32, 16) if floor.rng.random() < 0.5 else (16, 32)
        col, row = floor.rng.randrange(3, right - w), floor.rng.randrange(3, floor.height - d)
        if floor.clear(col, row, CLEAR_AROUND, w, d):
            floor.add((col, col + w, row, row + d))


def _specks(floor: _Floor, count: int) -> None:
    """Scan noise: specks of one to four cells where the floor around them is empty, until ``count``."""
    while len(floor.boxes) < count:
        w, d = floor.rng.choice(((1, 1), (1, 1), (2, 1), (1, 2), (2, 2)))
        col, row = floor.rng.randrange(0, floor.width - w), floor.rng.randrange(0, floor.height - d)
        if floor.clear(col, row, CLEAR_AROUND, w, d):
            floor.add((col, col + w, row, row + d))


def _task_points(floor: _Floor, split: int, rng: random.Random) -> dict[str, tuple[int, int]]:
    """Start, objects and targets at free cells: start at the corridor's west end, objects in the
    warehouse's aisles, targets in offices and aisles, far apart."""
    points = {"start": (3 + CORRIDOR // 2, floor.height // 2)}
    taken = [points["start"]]

    def draw(c_lo: int, c_hi: int) -> tuple[int, int]:
        while True:
            p = (rng.randrange(c_lo, c_hi), rng.randrange(CLEAR_POSE + 4, floor.height - CLEAR_POSE - 4))
            far = all(abs(p[0] - q[0]) + abs(p[1] - q[1]) >= 4 * CLEAR_POSE for q in taken)
            if far and floor.clear(p[0] - CLEAR_POSE // 2, p[1] - CLEAR_POSE // 2, CLEAR_POSE // 2, CLEAR_POSE, CLEAR_POSE):
                taken.append(p)
                return p

    for j in (1, 2, 3):
        points[f"object{j}"] = draw(split, floor.width)
        points[f"t{j}"] = draw(3, split) if j != 2 else draw(split, floor.width)
    return points


def _mission(kind: str) -> str:
    if kind == "goto":
        return "F GoTo(t2)\n"
    if kind == "any":
        return "F GoTo(t1) & F GoTo(t2) & F GoTo(t3)\n"
    objects = {"pickdrop": 1, "two": 2, "three": 3}[kind]
    chain = [f"PickUp[{j}] U DropOff[{j}, t{j}]" for j in range(1, objects + 1)]
    return " U ".join([*chain, "GoHome"]) + "\n"


def _world(floor: _Floor, points: dict[str, tuple[int, int]]) -> dict[str, Any]:
    def mm(cell: tuple[int, int]) -> list[int]:
        return [cell[0] * CELL + CELL // 2, cell[1] * CELL + CELL // 2]

    return {
        "workspace": {"x": [0, floor.width * CELL], "y": [0, floor.height * CELL]},
        "robot": {"start": mm(points["start"]), "heading": 0, "size": ROBOT_SIZE},
        "obstacles": [
            {"name": f"cell_block_{i}", "x": [c0 * CELL, c1 * CELL], "y": [r0 * CELL, r1 * CELL]}
            for i, (c0, c1, r0, r1) in enumerate(sorted(floor.boxes, key=lambda b: (b[2], b[0])), start=1)
        ],
        "objects": [{"id": j, "position": mm(points[f"object{j}"])} for j in (1, 2, 3)],
        "locations": {f"t{j}": mm(points[f"t{j}"]) for j in (1, 2, 3)},
    }
