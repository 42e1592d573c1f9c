"""The drawing pieces of the scenario families (scenarios.py): rooms, boxes, poses in front of an object,
slanted polygons, all as the plain data a world file holds."""

from __future__ import annotations

import math
import random
from typing import Any

from ..world import ConvexPolygon, Interval, Rect, convex_hull, pose_offset


def round10(value: float) -> int:
    return max(10, int(round(value / 10)) * 10)


def in_front_of(p: tuple[int, int], heading: float, robot_size: float) -> tuple[float, float]:
    """The reference point of a robot of ``robot_size`` facing ``p`` with ``heading``."""
    dx, dy = pose_offset(robot_size, heading)
    return (p[0] - dx, p[1] - dy)


def slanted_polygon(rng: random.Random) -> ConvexPolygon:
    """A convex polygon of 3 to 6 vertices on a circle of radius 800 to 1600 mm, turned by a random angle,
    vertices rounded to 10 mm; drawn again until some edge is slanted."""
    while True:
        centre = (rng.randrange(20, 81) * 100, rng.randrange(20, 81) * 100)
        radius, corners, turn = rng.uniform(800, 1600), rng.randrange(3, 7), rng.uniform(0, 2 * math.pi)
        points = [
            (
                float(round10(centre[0] + radius * math.cos(turn + 2 * math.pi * k / corners))),
                float(round10(centre[1] + radius * math.sin(turn + 2 * math.pi * k / corners))),
            )
            for k in range(corners)
        ]
        hull = convex_hull(points)
        if len(hull) >= 3:
            polygon = ConvexPolygon(hull)
            if not polygon.axis_aligned:
                return polygon


def bounds(shape: Rect | ConvexPolygon) -> tuple[float, float, float, float]:
    """The bounding box (x_lo, x_hi, y_lo, y_hi) of a rectangle or a polygon."""
    return shape.box if isinstance(shape, ConvexPolygon) else (shape.x.lo, shape.x.hi, shape.y.lo, shape.y.hi)


def boxes_apart(a: tuple[float, float, float, float], b: tuple[float, float, float, float], gap: float) -> bool:
    """Whether two bounding boxes (x_lo, x_hi, y_lo, y_hi) are at least ``gap`` apart along some axis."""
    return a[1] + gap <= b[0] or b[1] + gap <= a[0] or a[3] + gap <= b[2] or b[3] + gap <= a[2]


def room_world(width: int, height: int, start: list[int], obstacles: list[dict[str, Any]], robot_size: float) -> dict[str, Any]:
    """A world of a room with its robot at ``start``, heading 0."""
    return {
        "workspace": {"x": [0, width], "y": [0, height]},
        "robot": {"start": start, "heading": 0, "size": robot_size},
        "obstacles": obstacles,
    }


def obstacle(name: str, x: list[int], y: list[int]) -> dict[str, Any]:
    return {"name": name, "x": list(x), "y": list(y)}


def rect(x: list[float], y: list[float]) -> Rect:
    return Rect(x=Interval(lo=x[0], hi=x[1]), y=Interval(lo=y[0], hi=y[1]))
