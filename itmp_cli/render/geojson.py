"""The plan and its world as a GeoJSON FeatureCollection, for GIS and web map viewers.

Coordinates are world units on a plane (no geographic reference system): a viewer shows them as they
are. Polygons are closed rings, counter-clockwise as RFC 7946 asks.
"""

from __future__ import annotations

from typing import Any

from ..plan import dumps, robots_of, rounded
from ..world import Rect, World


def _ring(rect: Rect) -> list[list[list[float]]]:
    x0, x1, y0, y1 = (rounded(v) for v in (rect.x.lo, rect.x.hi, rect.y.lo, rect.y.hi))
    return [[[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]]


def _polygon_ring(vertices: tuple[tuple[float, float], ...]) -> list[list[list[float]]]:
    """A convex polygon obstacle's closed ring (the world keeps its vertices counter-clockwise)."""
    ring = [[rounded(x), rounded(y)] for x, y in vertices]
    return [ring + ring[:1]]


def _feature(geometry_type: str, coordinates: Any, properties: dict[str, Any]) -> dict[str, Any]:
    return {"type": "Feature", "geometry": {"type": geometry_type, "coordinates": coordinates}, "properties": properties}


def render_geojson(plan: dict[str, Any], world: World) -> str:
    """Workspace, obstacles, regions and locations, then the path as a LineString and each waypoint as a Point."""
    tasks: dict[int, list[str]] = {}
    for t in plan["tasks"]:
        tasks.setdefault(t["k"], []).append(t["task"])
    features = [_feature("Polygon", _ring(world.workspace), {"kind": "workspace"})]
    features += [
        _feature("Polygon", _ring(o) if isinstance(o, Rect) else _polygon_ring(o.polygon), {"kind": "obstacle", "name": o.name})
        for o in world.obstacles
    ]
    features += [_feature("Polygon", _ring(r), {"kind": "region", "name": n}) for n, r in sorted(world.regions.items())]
    features += [
        _feature("Point", [rounded(p[0]), rounded(p[1])], {"kind": "location", "name": n})
        for n, p in sorted(world.locations.items())
    ]
    [(_, waypoints)] = robots_of(plan)  # one robot: render() refuses a plan of several
    objective = plan["objective"]
    features.append(
        _feature(
            "LineString",
            [[w["x"], w["y"]] for w in waypoints],
            {"kind": "path", "objective": objective["kind"], "value": objective["value"], "horizon": plan["horizon"]},
        )
    )
    features += [
        _feature(
            "Point",
            [w["x"], w["y"]],
            {
                "kind": "waypoint",
                "k": w["k"],
                "primitive": w["primitive"],
                "object": w["object"],
                "theta": w["theta"],
                "carrying": w["carrying"],
                "tasks": tasks.get(w["k"], []),
            },
        )
        for w in waypoints
    ]
    return dumps({"type": "FeatureCollection", "features": features})
