"""The rules across the fields of a world, and the names they reserve.

``check_world`` runs them in a fixed order and stops at the first broken one, so a world with several
problems across fields always reports the same one (tests/world/test_world_messages.py pins the messages).
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING

from ..spec.format import format_point
from .shapes import FieldProblem, apart

if TYPE_CHECKING:
    from .schema import Robot, World

HOME = "home"
"""Target name that always means the robot's home."""
KEEP_OUT = "keep-out "
"""Key prefix of a keep-out region among the obstacles (``keep-out z``); no obstacle may be called so."""
WALL = "wall "
"""Key prefix of the workspace's walls among the obstacles (``wall left``)."""

Where = tuple[str | int, ...]
"""Where a field is written in the file (``("robots", 1, "start")``), for messages."""


def check_world(world: World) -> None:
    """Every rule across fields, in order; a FieldProblem at the first one broken."""
    _one_robot_or_a_fleet(world)
    _unique_robot_ids(world)
    _unique_object_ids_and_names(world)
    _obstacle_names(world)
    _door_names_and_places(world)
    _uncertainty_of_one_robot(world)
    if HOME in world.locations:
        raise FieldProblem(("locations", HOME), f"'{HOME}' is reserved for the robot's home; set robot.home instead")
    for where, robot in _robot_fields(world):
        _robot_placed(world, where, robot)
    _robots_apart(world)


def _one_robot_or_a_fleet(world: World) -> None:
    both = world.robot is not None and world.fleet and world.robot is not world.fleet[0]  # a fleet of one is its robot
    if both or (world.robot is None and not world.fleet):
        raise FieldProblem(
            ("robot",) if both else (),
            "give either robot: {...} (one robot) or robots: [{id: ..., ...}, ...], not both"
            if both
            else "missing key 'robot' (or 'robots', a list of robots each with an id)",
        )


def _unique_robot_ids(world: World) -> None:
    ids: dict[str, int] = {}
    for i, r in enumerate(world.fleet):
        if r.name in ids:
            raise FieldProblem(("robots", i, "id"), f"duplicate robot id '{r.name}'")
        ids[r.name] = i


def _unique_object_ids_and_names(world: World) -> None:
    """Object ids unique; names, where given, unique (object by object, id first)."""
    seen_ids: set[int] = set()
    seen_names: set[str] = set()
    for i, o in enumerate(world.objects):
        if o.id in seen_ids:
            raise FieldProblem(("objects", i, "id"), f"duplicate object id {o.id}")
        seen_ids.add(o.id)
        if o.name is not None:
            if o.name in seen_names:
                raise FieldProblem(("objects", i, "name"), f"duplicate object name '{o.name}'")
            seen_names.add(o.name)


def _obstacle_names(world: World) -> None:
    """What each obstacle is called unique, and none called as keep-out regions and walls are."""
    first_with: dict[str, int] = {}
    for i, key in enumerate(world.obstacle_keys()):
        if key.startswith((KEEP_OUT, WALL)):
            raise FieldProblem(("obstacles", i, "name"), f"an obstacle's name cannot begin with '{key.split()[0]} '")
        if key in first_with:
            pair = (first_with[key], i)
            unnamed = next((n for n in pair if world.obstacles[n].name is None), None)
            note = "" if unnamed is None else f" (what unnamed obstacle {unnamed + 1} is called)"
            named = i if unnamed is None else next(n for n in pair if n != unnamed)
            raise FieldProblem(("obstacles", named, "name"), f"duplicate obstacle name '{key}'{note}")
        first_with[key] = i


def _door_names_and_places(world: World) -> None:
    """Door names unique among doors and obstacles; each door meets the workspace (door by door)."""
    obstacle_names = set(world.obstacle_keys())
    door_names: set[str] = set()
    ws = world.workspace
    for i, d in enumerate(world.doors):
        if d.name in door_names or d.name in obstacle_names:
            raise FieldProblem(("doors", i, "name"), f"duplicate name '{d.name}' (doors and obstacles share names)")
        door_names.add(d.name)
        if d.x.hi <= ws.x.lo or d.x.lo >= ws.x.hi or d.y.hi <= ws.y.lo or d.y.lo >= ws.y.hi:
            # no path can cross it, so its p_open would be silently ignored: a typo in its coordinates, likely
            raise FieldProblem(
                ("doors", i),
                f"door '{d.name}' lies outside the workspace x [{ws.x.lo:g}, {ws.x.hi:g}], "
                f"y [{ws.y.lo:g}, {ws.y.hi:g}]: no path could cross it",
            )


def _uncertainty_of_one_robot(world: World) -> None:
    """Doors, speeds and deadlines only in a one-robot world (either form); a deadline only with the robot's speed."""
    if world.robot is None:
        speeds = [("robots", i, "speed") for i, r in enumerate(world.fleet) if r.speed is not None]
        uncertain = [("doors",)] * bool(world.doors) + [("deadline",)] * (world.deadline is not None) + speeds
        if uncertain:
            raise FieldProblem(
                uncertain[0], "doors, speeds and deadlines are for one robot only (not yet for robots: [...])", at_key=True
            )
    if world.deadline is not None and (world.robot is None or world.robot.speed is None):
        raise FieldProblem(("deadline",), "a deadline needs the robot's speed: robot.speed: {min, max}")


def _robot_fields(world: World) -> list[tuple[Where, Robot]]:
    """Each robot with where it is written (``robot`` or ``robots[i]``), for messages."""
    if not world.fleet:
        return [(("robot",), world.robot)]
    return [(("robots", i), r) for i, r in enumerate(world.fleet)]


def _robot_placed(world: World, where: Where, robot: Robot) -> None:
    """A robot's start and home inside the workspace and out of every obstacle inflated by its clearance."""
    points = [(where + ("start",), robot.start)]
    if robot.home is not None:
        points.append((where + ("home",), robot.home))
    for i, o in enumerate(world.objects):
        if o.blocks and world.body_box(o.id, o.position, robot).strictly_contains(robot.start):
            raise FieldProblem(("objects", i, "position"), f"object {o.id} blocks and lies under the robot's start")
    for loc, p in points:
        if not world.workspace.contains(p):
            raise FieldProblem(loc, f"{format_point(p)} lies outside the workspace")
        for key, rect in [*world.inflated_obstacles(robot), *world.inflated_polygons(robot)]:
            if rect.strictly_contains(p):
                raise FieldProblem(
                    loc,
                    f"{format_point(p)} lies inside {world.describe_obstacle(key)} inflated by the robot's clearance "
                    f"{robot.clearance:g}",
                )


def _robots_apart(world: World) -> None:
    """No two robots' footprints overlap at their starts, nor at their homes."""
    for field in ("start", "home_point"):
        for (_, a), (wb, b) in itertools.combinations(_robot_fields(world), 2):
            pa, pb = getattr(a, field), getattr(b, field)
            if not apart(pa, pb, (a.size + b.size) / 2):
                key = "start" if field == "start" else ("home" if b.home is not None else "start")
                raise FieldProblem(
                    wb + (key,),
                    f"robot '{b.name}' {'starts' if field == 'start' else 'has its home'} at {format_point(pb)}, "
                    f"overlapping robot '{a.name}' at {format_point(pa)}: keep them {(a.size + b.size) / 2:g} apart "
                    "along x or y",
                )
