"""A map becomes the text of a world file: the workspace, the obstacles, and the robot (given or to fill in)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError, WorldError
from ..world import parse_world
from .rectangles import drop_specks, partition
from .source import OCCUPIED, UNKNOWN, OccupancyGrid, load_map

UNITS = {"m": 1.0, "mm": 1000.0}
"""World unit → its number per metre (a map's resolution and origin are in metres)."""
DECIMALS = {"m": 6, "mm": 3}
"""Decimals written per unit: a micrometre either way."""
UNKNOWN_AS = ("occupied", "free")


@dataclass(frozen=True)
class ImportOptions:
    """What ``itmp import-map`` is asked for; lengths in world units."""

    units: str = "m"
    unknown: str = "occupied"
    """What unknown cells are: occupied by default, since a robot should not plan through space never seen."""
    min_area: float = 0.0
    """Occupied components (4-connected) of smaller area are dropped, in world units²."""
    inflate: float = 0.0
    """Every rectangle grows by this much on each side (clipped to the workspace)."""
    robot_start: tuple[float, float] | None = None
    robot_size: float | None = None

    def __post_init__(self) -> None:
        if self.units not in UNITS:
            raise InputError(f"--units is one of {', '.join(UNITS)}, got '{self.units}'")
        if self.unknown not in UNKNOWN_AS:
            raise InputError(f"--unknown is one of {', '.join(UNKNOWN_AS)}, got '{self.unknown}'")
        for option, value in (("--min-area", self.min_area), ("--inflate", self.inflate)):
            if not math.isfinite(value) or value < 0:
                raise InputError(f"{option} needs a finite number >= 0, got {value:g}")
        if (self.robot_start is None) != (self.robot_size is None):
            raise InputError("give --robot-start and --robot-size together (or neither, to fill the robot in by hand)")
        if self.robot_size is not None and not (math.isfinite(self.robot_size) and self.robot_size > 0):
            raise InputError(f"--robot-size needs a finite number > 0, got {self.robot_size:g}")
        if self.robot_start is not None and not all(math.isfinite(v) for v in self.robot_start):
            raise InputError("--robot-start needs two finite numbers X,Y")


@dataclass(frozen=True)
class Imported:
    """The world's text, and what the command line reports about it."""

    text: str
    grid: OccupancyGrid
    obstacles: int
    occupied_cells: int
    unknown_cells: int


def _number(value: float, units: str) -> str:
    text = f"{round(value, DECIMALS[units]):.{DECIMALS[units]}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def world_text(grid: OccupancyGrid, options: ImportOptions, source: str) -> tuple[str, int]:
    """The world file's text and its number of obstacles."""
    scale, units = UNITS[options.units], options.units
    cell_area = (grid.resolution * scale) ** 2
    mask = grid.cells == OCCUPIED
    if options.unknown == "occupied":
        mask |= grid.cells == UNKNOWN
    if options.min_area > 0:
        mask = drop_specks(mask, options.min_area / cell_area)
    rects = partition(mask)
    xs = (grid.origin[0] + np.arange(grid.columns + 1) * grid.resolution) * scale
    ys = (grid.origin[1] + np.arange(grid.rows + 1) * grid.resolution) * scale
    lo_x, hi_x, lo_y, hi_y = xs[0], xs[-1], ys[0], ys[-1]
    num = lambda v: _number(float(v), units)  # noqa: E731
    lines = [
        f"# World made by 'itmp import-map' from {source} (image {grid.image}: {grid.columns} x {grid.rows} cells of "
        f"{grid.resolution:g} m, {grid.mode} mode).",
        f"# Coordinates in {units}. Unknown cells were taken as {options.unknown}; each obstacle is a rectangle of "
        "occupied cells, and no two overlap"
        + (f" before growing by --inflate {options.inflate:g}." if options.inflate > 0 else "."),
        f"workspace: {{x: [{num(lo_x)}, {num(hi_x)}], y: [{num(lo_y)}, {num(hi_y)}]}}",
    ]
    if options.robot_start is None:
        lines += [
            f"# Fill in the robot ({units}) before planning: this world loads only once the robot is given.",
            "# robot: {start: [X, Y], heading: 0, size: SIZE}",
        ]
    else:
        x, y = options.robot_start
        lines.append(f"robot: {{start: [{num(x)}, {num(y)}], size: {num(options.robot_size)}}}")
    if len(rects) == 0:
        lines.append("obstacles: []")
    else:
        lines.append("obstacles:")
        grow = options.inflate
        for n, (r0, r1, c0, c1) in enumerate(rects.tolist(), start=1):
            x0, x1 = max(xs[c0] - grow, lo_x), min(xs[c1] + grow, hi_x)
            y0, y1 = max(ys[r0] - grow, lo_y), min(ys[r1] + grow, hi_y)
            lines.append(f"  - {{name: cell_block_{n}, x: [{num(x0)}, {num(x1)}], y: [{num(y0)}, {num(y1)}]}}")
    return "\n".join(lines) + "\n", len(rects)


def import_map(path: str | Path, options: ImportOptions) -> Imported:
    """Read the map and make its world; with a robot given, the world is validated as a world file is."""
    grid = load_map(path)
    text, count = world_text(grid, options, Path(path).name)
    if options.robot_start is not None:
        try:
            parse_world(text, "the imported world")
        except WorldError as e:
            raise InputError(f"the robot does not fit the map: {e.message}") from None
    occupied = int(np.count_nonzero(grid.cells == OCCUPIED))
    unknown = int(np.count_nonzero(grid.cells == UNKNOWN))
    return Imported(text, grid, count, occupied, unknown)
