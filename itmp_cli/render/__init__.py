"""Plan renderers: each turns a plan's JSON form into the text of one output format."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..plan import robots_of

if TYPE_CHECKING:
    from ..world import World

FORMATS = ("table", "json", "csv", "nav2", "geojson")


def render(
    format_name: str,
    plan: dict[str, Any],
    world: World | None = None,
    frame: str = "map",
    units: str = "m",
    robot: str | None = None,
) -> str:
    """The plan in one of FORMATS; each renderer is imported only when asked for.

    ``geojson`` draws the world too, so it needs it; ``frame``, ``units`` and ``robot`` (whose poses, in a
    plan of several robots) are nav2's (docs/output.md)."""
    several = len(robots_of(plan)) > 1
    if several and (format_name == "geojson" or (format_name == "nav2" and robot is None)):
        from ..errors import InputError

        hint = " (--format nav2: one robot's with --robot ID, or a file per robot with -o DIR)" if format_name == "nav2" else ""
        raise InputError(f"--format {format_name} writes one robot's plan; a plan of several robots is json, table or csv{hint}")
    if format_name == "table":
        from .table import render_table

        return render_table(plan)
    if format_name == "csv":
        from .csv import render_csv

        return render_csv(plan)
    if format_name == "json":
        from ..plan import dumps

        return dumps(plan)
    if format_name == "nav2":
        from .nav2 import render_nav2

        return render_nav2(plan, frame, units, world, robot if several else None)
    if format_name == "geojson":
        if world is None:
            raise ValueError("the geojson format draws the world: pass it")
        from .geojson import render_geojson

        return render_geojson(plan, world)
    raise ValueError(f"unknown format {format_name!r}")
