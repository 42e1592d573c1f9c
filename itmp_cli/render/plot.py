"""A picture of a plan (PNG or SVG): the world, the path and the tasks, to read a plan at a glance.

This file writes the picture and draws the world (workspace, obstacles, regions, places); the plan over
it is plot_plan.py's, the labels' placement plot_labels.py's. matplotlib is optional, so it is imported
only when a picture is asked for, and through ``Figure`` + ``FigureCanvasAgg`` so that no global
backend is chosen.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import InputError
from ..io_util import write_atomic_with
from ..plan import robots_of
from ..spec.format import format_number
from ..world import ConvexPolygon, Rect, World
from .plot_labels import Label, Scene, place_labels
from .plot_plan import PATH_COLOUR, draw_fleet, draw_objects, draw_path

if TYPE_CHECKING:
    from matplotlib.axes import Axes

PLOT_FORMATS = {".png": "png", ".svg": "svg"}
"""File suffix → matplotlib output format."""

FIGSIZE = (12.0, 6.4)
DPI = 110
_RC = {
    "svg.hashsalt": "itmp",  # fixed ids in the SVG: the same plan gives the same file
    "svg.fonttype": "none",  # real <text> elements: searchable, selectable
    "font.size": 9,
}
_METADATA = {"png": {"Software": None}, "svg": {"Date": None}}
_NO_MATPLOTLIB = (
    "plotting needs matplotlib: pip install matplotlib, or install itmp with its plot extra ('.[plot]' from a checkout)"
)

PLACE_COLOUR = "#2b7a3d"


def check_plot_path(path: str | Path) -> str:
    """The format ``path`` asks for, once sure it can be drawn.

    The CLI calls it before planning, so neither a typo nor a missing matplotlib costs a solve.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in PLOT_FORMATS:
        raise InputError(f"a plot is written as {' or '.join(PLOT_FORMATS)}, got '{path}'")
    if importlib.util.find_spec("matplotlib") is None:
        raise InputError(_NO_MATPLOTLIB)
    folder = Path(path).resolve().parent
    if not folder.is_dir():
        raise InputError(f"cannot write {path}: the folder {folder} does not exist")
    return PLOT_FORMATS[suffix]


def render_plot(plan: dict[str, Any], world: World, path: str | Path, title_extra: str = "") -> None:
    """Draw ``plan`` (its JSON form, docs/output.md) over ``world`` and write it atomically to ``path``."""
    fmt = check_plot_path(path)
    try:
        import matplotlib
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise InputError(_NO_MATPLOTLIB) from None

    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        scene = _draw(ax, plan, world)
        ax.set_title(_title(plan, title_extra))
        _legend(ax)
        # Labels are placed in display coordinates, so the layout must not move after.
        fig.draw_without_rendering()
        fig.set_layout_engine("none")
        place_labels(ax, scene, fig.canvas.get_renderer())
        try:
            write_atomic_with(path, lambda tmp: fig.savefig(tmp, format=fmt, metadata=_METADATA[fmt]))
        except OSError as e:
            raise InputError(f"cannot write {path}: {e.strerror}") from None


def _legend(ax: Axes) -> None:
    """One entry per kind of mark, beside the map; the heading arrows get a line-like stand-in."""
    from matplotlib.lines import Line2D

    handles, names = ax.get_legend_handles_labels()
    if "path" in names:  # a one-robot plan draws its headings
        at = names.index("path") + 1
        handles.insert(at, Line2D([], [], color=PATH_COLOUR, marker=">", markersize=5, linewidth=1))
        names.insert(at, "heading")
    ax.legend(handles, names, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0, fontsize=8.5, frameon=False)


def _title(plan: dict[str, Any], extra: str) -> str:
    objective = plan["objective"]
    status = plan["status"] + (f" ({plan['optimality']})" if plan.get("optimality") else "")
    parts = [
        f"{objective['kind']} = {format_number(objective['value'])}",
        status,
        f"solver {plan['solver']['name']}" + ("" if plan["solver"].get("used", True) else " (not needed)"),
        f"horizon {plan['horizon']}",
    ]
    return "  ·  ".join(parts + ([extra] if extra else []))


def _draw(ax: Axes, plan: dict[str, Any], world: World) -> Scene:
    """Draw everything but the movable labels."""
    ws = world.workspace
    span = max(ws.x.hi - ws.x.lo, ws.y.hi - ws.y.lo)
    margin = 0.04 * span
    ax.set_xlim(ws.x.lo - margin, ws.x.hi + margin)
    ax.set_ylim(ws.y.lo - margin, ws.y.hi + margin)
    ax.set_aspect("equal")
    ax.set_facecolor("#ececec")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    scene = Scene()
    _draw_world(ax, world)
    robots = robots_of(plan)
    if len(robots) > 1:
        draw_fleet(ax, robots, world, scene)
    else:
        draw_path(ax, plan, world, span, scene)
    draw_objects(ax, plan, scene)
    _draw_places(ax, world, scene)
    return scene


def _draw_world(ax: Axes, world: World) -> None:
    """Workspace, obstacles over their inflation (where the robot's reference point may not go), regions."""
    from matplotlib.patches import Polygon, Rectangle

    ws = world.workspace
    area = Rectangle(
        (ws.x.lo, ws.y.lo), ws.x.hi - ws.x.lo, ws.y.hi - ws.y.lo, facecolor="white", edgecolor="black", linewidth=1.2, zorder=0
    )
    ax.add_patch(area)

    def rect(r: Rect, label: str | None, **style: Any) -> None:
        patch = Rectangle((r.x.lo, r.y.lo), r.x.hi - r.x.lo, r.y.hi - r.y.lo, label=label, **style)
        ax.add_patch(patch)
        patch.set_clip_path(area)  # what lies beyond the workspace is of no interest

    def polygon(p: ConvexPolygon, label: str | None, **style: Any) -> None:
        patch = Polygon(p.vertices, closed=True, label=label, edgecolor="none", **style)
        ax.add_patch(patch)
        patch.set_clip_path(area)

    clearance = format_number(world.robots[0].clearance)
    grown = [(rect, r, {"edgecolor": "none"}) for _, r in world.inflated_obstacles()]
    grown += [(polygon, p, {}) for _, p in world.inflated_polygons()]
    for i, (draw, shape, style) in enumerate(grown):  # one legend entry for rectangles and polygons alike
        draw(shape, f"obstacle + clearance {clearance}" if i == 0 else None, facecolor="#c4c4c4", zorder=1, **style)
    for i, (ob, key) in enumerate(zip(world.obstacles, world.obstacle_keys())):
        if isinstance(ob, Rect):
            rect(ob, "obstacle" if i == 0 else None, facecolor="#3d3d3d", edgecolor="none", zorder=2)
            centre = ((ob.x.lo + ob.x.hi) / 2, (ob.y.lo + ob.y.hi) / 2)
        else:
            polygon(ob.shape, "obstacle" if i == 0 else None, facecolor="#3d3d3d", zorder=2)
            centre = (sum(v[0] for v in ob.polygon) / len(ob.polygon), sum(v[1] for v in ob.polygon) / len(ob.polygon))
        ax.text(
            *centre,
            key,
            color="white",
            fontsize=8,
            ha="center",
            va="center",
            zorder=3,
            clip_on=True,
        )
    for i, (name, r) in enumerate(sorted(world.regions.items())):
        rect(r, "region" if i == 0 else None, facecolor="none", edgecolor=PLACE_COLOUR, linestyle="--", linewidth=1.2, zorder=3)
        ax.annotate(
            name,
            (r.x.lo, r.y.hi),
            xytext=(3, -3),
            textcoords="offset points",
            color=PLACE_COLOUR,
            fontsize=8.5,
            style="italic",
            ha="left",
            va="top",
            zorder=3,
            annotation_clip=True,
        )


def _draw_places(ax: Axes, world: World, scene: Scene) -> None:
    """Named locations, the robot's home among them, since a mission can name it."""
    homes = (
        {"home": world.robots[0].home_point} if len(world.robots) == 1 else {f"home@{r.name}": r.home_point for r in world.robots}
    )
    places = {**homes, **world.locations}
    ax.plot(
        [p[0] for p in places.values()],
        [p[1] for p in places.values()],
        linestyle="none",
        marker="D",
        markersize=5,
        color=PLACE_COLOUR,
        zorder=8,
        label="location",
    )
    for name, p in sorted(places.items()):
        scene.markers.append(tuple(p))
        scene.labels.append(Label(tuple(p), name, dict(color=PLACE_COLOUR, fontsize=8.5, style="italic")))
