"""The visibility graph among rectangles and convex polygons: exact shortest paths by Dijkstra
(networkx, loaded only when a graph is built), Euclidean, or Manhattan among polygons with L1 edge
lengths (``geometry.py`` says why that is exact).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from ..world import ConvexPolygon, Pt, Rect
from .plane import box_meets, boxes_meeting, enters_polygon, free, segment_is_free

_VIRTUAL_ORIGIN = "virtual origin"
"""A node label that cannot clash with the coordinate-pair nodes of the visibility graph."""


class VisibilityGraph:
    """Terminals and free obstacle corners, joined where the straight segment between them is free.

    A shortest path is taut, so it bends only at a point whose free neighbourhood is not convex. Away
    from obstacle corners the free space near a point is an intersection of closed half-planes (the
    obstacle edges and workspace sides through it), a convex cone, so workspace corners and crossings
    of obstacle edges with each other or with the workspace boundary are never needed as bends.
    """

    def __init__(
        self,
        terminals: Sequence[Pt],
        workspace: Rect,
        obstacles: Sequence[Rect | ConvexPolygon],
        length: Callable[[Pt, Pt], float] = math.dist,
    ):
        import networkx  # only visibility graphs need it: kept off the start-up path

        boxes = boxes_meeting(workspace, [o for o in obstacles if isinstance(o, Rect)])
        # a convex polygon's corners are its vertices, and its free neighbourhood elsewhere is a half-plane
        polygons = [o for o in obstacles if isinstance(o, ConvexPolygon) and box_meets(o.box, workspace)]
        corners = [(x, y) for x_lo, x_hi, y_lo, y_hi in boxes for x in (x_lo, x_hi) for y in (y_lo, y_hi)]
        corners += [v for o in polygons for v in o.vertices]
        vertices = list(dict.fromkeys([*terminals, *(c for c in corners if free(c, workspace, obstacles))]))
        self.graph = networkx.Graph()
        self.graph.add_nodes_from(vertices)
        for i, p in enumerate(vertices):
            self.graph.add_weighted_edges_from(
                (p, q, length(p, q))
                for q in vertices[i + 1 :]
                if segment_is_free(p, q, boxes) and not any(enters_polygon(p, q, o) for o in polygons)
            )

    def search(self, sources: dict[Pt, float], targets: Sequence[Pt]) -> dict[Pt, tuple[float, list[Pt]]]:
        """Dijkstra from a virtual origin joined to each source by an edge weighing the source's cost."""
        import networkx

        self.graph.add_weighted_edges_from((_VIRTUAL_ORIGIN, p, cost) for p, cost in sources.items())
        try:
            distances, paths = networkx.single_source_dijkstra(self.graph, _VIRTUAL_ORIGIN)
        finally:
            self.graph.remove_node(_VIRTUAL_ORIGIN)
        return {t: (distances[t], paths[t][1:]) for t in targets if t in distances}
