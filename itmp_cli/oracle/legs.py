"""Exact shortest Manhattan distances between the points each robot of a fleet can be at: its start,
its home, and the poses of the events a mission makes certain. The path-cover bound (``cover.py``) and
the first plan's split of jobs over the robots (``allocation.py``) read the same tables.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..world import Pt, Robot, World
from .geometry import distance_table
from .plane import as_point

INF = math.inf


class LegLengths:
    """Exact shortest Manhattan distances between the points each robot can be at, one table per robot."""

    def __init__(self, world: World, events: Sequence[dict[str, tuple[Pt, ...]]]):
        """``events``: for each event, the points each robot that may do it can be at then."""
        # Robots of one size and margin see the same obstacles and poses: one table for all of them.
        alike: dict[tuple[float, float], list[Robot]] = {}
        for r in world.robots:
            alike.setdefault((r.size, r.margin), []).append(r)
        self.tables: dict[str, dict[Pt, dict[Pt, float]]] = {}
        for group in alike.values():
            points = [p for r in group for p in (r.start, r.home_point, *(p for poses in events for p in poses.get(r.name, ())))]
            obstacles = [box for _, box in world.inflated_obstacles(group[0])]
            table = distance_table([as_point(p) for p in points], world.workspace, obstacles)
            self.tables.update((r.name, table) for r in group)

    def between(self, robot: str, a: tuple[Pt, ...], b: tuple[Pt, ...]) -> float:
        table = self.tables[robot]
        return min((table.get(as_point(p), {}).get(as_point(q), INF) for p in a for q in b), default=INF)
