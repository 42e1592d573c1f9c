"""The plan drawn over the world: one robot's path with its loads, headings, footprints and tasks, or
each robot's path of a fleet in its own colour with where it waits; the objects where they start and end."""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

from ..plan import HANDLING, robots_of
from ..spec.format import format_number
from ..world import World
from .plot_labels import Label, Scene
from .waiting import waits

if TYPE_CHECKING:
    from matplotlib.axes import Axes

PATH_COLOUR = "#1f5fbf"
LOAD_COLOUR = "#f0a030"
TASK_COLOUR = "#c0262d"
OBJECT_COLOUR = "#8a4fbf"
FLEET_COLOURS = ("#1f5fbf", "#d4541a", "#2a9d8f", "#9b2fae", "#6b7a12", "#b5176b")
"""One colour per robot of a fleet, in the world's order (repeated past six)."""


def draw_fleet(ax: Axes, robots: list[tuple[str | None, list[dict[str, Any]]]], world: World, scene: Scene) -> None:
    """Each robot's path in its own colour, its footprint at the start, its waypoints numbered, and a ring
    where it waits for the others."""
    from matplotlib.patches import Polygon

    for n, (name, waypoints) in enumerate(robots):
        colour = FLEET_COLOURS[n % len(FLEET_COLOURS)]
        xs, ys = [w["x"] for w in waypoints], [w["y"] for w in waypoints]
        ax.plot(xs, ys, color=colour, linewidth=1.6, zorder=5, label=f"robot {name}")
        ax.plot(xs, ys, linestyle="none", marker="o", markersize=4.5, markerfacecolor="white", markeredgecolor=colour, zorder=7)
        scene.lines += zip(zip(xs, ys), zip(xs[1:], ys[1:]))
        start = waypoints[0]
        size = world.robot_named(name).size
        ax.add_patch(
            Polygon(
                _footprint((start["x"], start["y"]), start["theta"], size),
                closed=True,
                facecolor=colour,
                alpha=0.2,
                edgecolor=colour,
                linewidth=0.6,
                zorder=4.5,
            )
        )
        for p, ks in _by_position(((w["x"], w["y"]), w["k"]) for w in waypoints).items():
            scene.markers.append(p)
            scene.labels.append(Label(p, f"{name}: " + ",".join(map(str, ks)), dict(color=colour, fontsize=8.5)))
        waiting = waits(waypoints, [ws for other, ws in robots if other != name])
        if waiting:
            ax.plot(
                [waypoints[k]["x"] for k in sorted(waiting)],
                [waypoints[k]["y"] for k in sorted(waiting)],
                linestyle="none",
                marker="o",
                markersize=13,
                markerfacecolor="none",
                markeredgecolor=colour,
                markeredgewidth=1.8,
                zorder=8,
                label=f"{name} waits",
            )


def draw_path(ax: Axes, plan: dict[str, Any], world: World, span: float, scene: Scene) -> None:
    """The path, the steps under load, headings, footprints, waypoint numbers and task events."""
    from matplotlib.patches import FancyArrowPatch, Polygon

    waypoints = plan["waypoints"]
    xs = [w["x"] for w in waypoints]
    ys = [w["y"] for w in waypoints]
    band_label: str | None = "carrying"
    for a, b in zip(waypoints, waypoints[1:]):
        if a["carrying"] is not None and b["carrying"] is not None:
            ax.plot(
                [a["x"], b["x"]],
                [a["y"], b["y"]],
                color=LOAD_COLOUR,
                linewidth=7,
                alpha=0.5,
                solid_capstyle="round",
                zorder=4,
                label=band_label,
            )
            band_label = None
    ax.plot(xs, ys, color=PATH_COLOUR, linewidth=1.6, zorder=5, label="path")
    scene.lines += zip(zip(xs, ys), zip(xs[1:], ys[1:]))
    for a, b in zip(waypoints, waypoints[1:]):
        # Heads at 40 % of each step, so a step retraced backwards shows its own head.
        (x0, y0), (x1, y1) = (a["x"], a["y"]), (b["x"], b["y"])
        if (x0, y0) != (x1, y1):
            ax.add_patch(
                FancyArrowPatch(
                    (x0 + 0.3 * (x1 - x0), y0 + 0.3 * (y1 - y0)),
                    (x0 + 0.4 * (x1 - x0), y0 + 0.4 * (y1 - y0)),
                    arrowstyle="-|>",
                    mutation_scale=12,
                    linewidth=0,
                    color=PATH_COLOUR,
                    shrinkA=0,
                    shrinkB=0,
                    zorder=6,
                )
            )

    events = task_events(plan, world)
    size = world.robots[0].size
    task_poses = {(waypoints[k]["x"], waypoints[k]["y"], waypoints[k]["theta"]) for k in {0, *events}}
    for n, (x, y, theta) in enumerate(sorted(task_poses)):
        ax.add_patch(
            Polygon(
                _footprint((x, y), theta, size),
                closed=True,
                facecolor="#7a9cd6",
                alpha=0.25,
                edgecolor=PATH_COLOUR,
                linewidth=0.6,
                zorder=4.5,
                label=f"footprint {format_number(size)}" if n == 0 else None,
            )
        )

    poses = sorted({(w["x"], w["y"], w["theta"]) for w in waypoints})
    length = 0.035 * span
    us = [length * math.cos(math.radians(p[2])) for p in poses]
    vs = [length * math.sin(math.radians(p[2])) for p in poses]
    ax.quiver(
        [p[0] for p in poses],
        [p[1] for p in poses],
        us,
        vs,
        angles="xy",
        scale_units="xy",
        scale=1,
        width=0.0022,
        headwidth=4,
        color=PATH_COLOUR,
        zorder=6,
    )
    scene.lines += [((x, y), (x + u, y + v)) for (x, y, _), u, v in zip(poses, us, vs)]

    ax.plot(
        xs,
        ys,
        linestyle="none",
        marker="o",
        markersize=4.5,
        markerfacecolor="white",
        markeredgecolor=PATH_COLOUR,
        zorder=7,
        label="waypoint (k)",
    )
    for p, ks in _by_position(((w["x"], w["y"]), w["k"]) for w in waypoints).items():
        scene.markers.append(p)
        scene.labels.append(Label(p, ",".join(map(str, ks)), dict(color=PATH_COLOUR, fontsize=8.5)))

    at_pose = _by_position(((waypoints[k]["x"], waypoints[k]["y"]), f"{e} @ {k}") for k in sorted(events) for e in events[k])
    if at_pose:
        ax.plot(
            [p[0] for p in at_pose],
            [p[1] for p in at_pose],
            linestyle="none",
            marker="*",
            markersize=13,
            color=TASK_COLOUR,
            markeredgecolor="white",
            markeredgewidth=0.6,
            zorder=8,
            label="task",
        )
    task_labels = [
        Label(p, "\n".join(texts), dict(color=TASK_COLOUR, fontsize=9, fontweight="bold")) for p, texts in at_pose.items()
    ]
    scene.labels[:0] = task_labels  # placed first: they matter most


def task_events(plan: dict[str, Any], world: World) -> dict[int, list[str]]:
    """Task events by instant: the mission's task atoms, and each pick-up or drop-off no atom names (an
    object called as the tasks list calls it: by its name where the world gives one)."""
    named = {o.id: o.name for o in world.objects if o.name is not None}
    events: dict[int, list[str]] = defaultdict(list)
    for t in plan["tasks"]:
        events[t["k"]].append(t["task"])
    for w in plan["waypoints"]:
        name = f"{w['primitive']}[{named.get(w['object'], w['object'])}"
        if w["primitive"] in HANDLING and not any(e == name + "]" or e.startswith(name + ",") for e in events[w["k"]]):
            events[w["k"]].append(name + "]")
    return events


def draw_objects(ax: Axes, plan: dict[str, Any], scene: Scene) -> None:
    """Each object where it starts (hollow) and where the plan leaves it (filled)."""
    waypoints = robots_of(plan)[0][1]  # each robot's waypoints say where every object lies
    start, end = waypoints[0]["objects"], waypoints[-1]["objects"]
    ids = sorted(start, key=int)
    if not ids:
        return
    for where, face, name in ((start, "none", "object: start"), (end, OBJECT_COLOUR, "object: end")):
        ax.plot(
            [where[j][0] for j in ids],
            [where[j][1] for j in ids],
            linestyle="none",
            marker="s",
            markersize=8,
            markerfacecolor=face,
            markeredgecolor=OBJECT_COLOUR,
            zorder=8,
            label=name,
        )
    for j in ids:
        for p in dict.fromkeys([tuple(start[j]), tuple(end[j])]):
            scene.markers.append(p)
            scene.labels.append(Label(p, f"obj {j}", dict(color=OBJECT_COLOUR, fontsize=8.5)))


def _by_position(items: Iterable[tuple[tuple[float, float], Any]]) -> dict[tuple[float, float], list[Any]]:
    """Values grouped by point, in first-seen order: one label per point instead of a pile."""
    grouped: dict[tuple[float, float], list[Any]] = {}
    for p, value in items:
        grouped.setdefault((float(p[0]), float(p[1])), []).append(value)
    return grouped


def _footprint(centre: tuple[float, float], theta: float, size: float) -> list[tuple[float, float]]:
    """Corners of the robot's square footprint, turned to its heading."""
    c, s = math.cos(math.radians(theta)), math.sin(math.radians(theta))
    h = size / 2
    return [(centre[0] + c * u - s * v, centre[1] + s * u + c * v) for u, v in ((-h, -h), (h, -h), (h, h), (-h, h))]
