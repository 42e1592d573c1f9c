"""The plan as ROS 2 poses: the goal of nav2's FollowWaypoints action, a list of geometry_msgs/PoseStamped.

The text holds only the message's own fields, since ROS's message readers (``ros2 action send_goal``,
``rosidl_runtime_py.set_message_fields``) refuse any other; the step and its task go in a comment above
each pose (docs/output.md). Each pose faces along the path, as nav2's followers expect, except where the
plan's heading matters (docs/output.md, "nav2").
"""

from __future__ import annotations

import math
import re
from typing import TYPE_CHECKING, Any

from ..plan import HANDLING, Primitive, robots_of

if TYPE_CHECKING:
    from ..world import World

UNITS = {"m": 1.0, "mm": 0.001}
"""World unit → metres per unit: ROS positions are in metres."""
DECIMALS = 6
_PLAIN = re.compile(r"[A-Za-z0-9_/.-]+")
_ROBOT = re.compile(r"@([^\s@]+)$")
"""A task of one robot ends in ``@ID`` (``GoTo(east)@r1``)."""


def _num(value: float) -> str:
    r = round(value, DECIMALS)
    return repr(0.0 if r == 0 else r)


def robot_waypoints(plan: dict[str, Any], robot: str | None) -> list[dict[str, Any]]:
    """The waypoints of ``robot`` (None: the plan's one robot; a plan of several needs a name)."""
    robots = robots_of(plan)
    if robot is None:
        [(_, waypoints)] = robots  # one robot: render() asks for a name with several
        return waypoints
    return next(ws for name, ws in robots if name == robot)


def _tasks_by_step(plan: dict[str, Any], robot: str | None, waypoints: list[dict[str, Any]]) -> dict[int, list[str]]:
    """Each instant's tasks, in a plan of several robots those of ``robot``: the tasks that name it, and the
    tasks that name no robot where its step is of their kind (a PickUp of the pick-ups, a GoTo of the rest)."""
    steps = {w["k"]: w["primitive"] for w in waypoints}
    tasks: dict[int, list[str]] = {}
    for t in plan["tasks"]:
        named = _ROBOT.search(t["task"])
        if robot is not None and named is not None and named.group(1) != robot:
            continue
        if robot is not None and named is None:
            kind = next((p for p in HANDLING if t["task"].startswith(p)), Primitive.GOTO)
            if steps.get(t["k"]) != kind:
                continue
        tasks.setdefault(t["k"], []).append(t["task"])
    return tasks


def pose_steps(plan: dict[str, Any], robot: str | None = None) -> list[tuple[dict[str, Any], list[str]]]:
    """The waypoints that become poses, each with its tasks: every GoTo end and every task instant."""
    waypoints = robot_waypoints(plan, robot)
    tasks = _tasks_by_step(plan, robot, waypoints)
    moves = (Primitive.GOTO, *HANDLING)
    return [(w, tasks.get(w["k"], [])) for w in waypoints if w["k"] > 0 and (w["primitive"] in moves or w["k"] in tasks)]


def headings(waypoints: list[dict[str, Any]], keep_clear: set[int]) -> dict[int, float]:
    """The yaw of each instant's pose, in degrees: along the step that ended there; the plan's heading at a
    PickUp or DropOff (the approach heading it needs) and while a load of ``keep_clear`` is held (its
    footprint was checked at that heading); at a step that does not move, the heading before it."""
    heading = float(waypoints[0]["theta"])
    yaw = {waypoints[0]["k"]: heading}
    for before, w in zip(waypoints, waypoints[1:]):
        dx, dy = w["x"] - before["x"], w["y"] - before["y"]
        if w["primitive"] in HANDLING or w.get("carrying") in keep_clear:
            heading = float(w["theta"])
        elif dx or dy:
            heading = math.degrees(math.atan2(dy, dx)) % 360
        yaw[w["k"]] = heading
    return yaw


def render_nav2(
    plan: dict[str, Any], frame: str = "map", units: str = "m", world: World | None = None, robot: str | None = None
) -> str:
    """YAML of ``poses:``, positions in metres (world coordinates times the unit's metres), each pose facing
    along the path (``headings``; ``world`` says which loads keep clear). ``robot``: whose poses, in a plan
    of several robots."""
    scale = UNITS[units]
    frame_text = frame if _PLAIN.fullmatch(frame) else '"' + frame.replace("\\", "\\\\").replace('"', '\\"') + '"'
    steps = pose_steps(plan, robot)
    keep_clear = set() if world is None else {o.id for o in world.objects if o.keep_clear}
    yaw = headings(robot_waypoints(plan, robot), keep_clear)
    whose = "" if robot is None else f" of robot {robot}"
    lines = [
        f"# itmp plan for nav2: {len(steps)} poses{whose} (nav2_msgs/action/FollowWaypoints goal, geometry_msgs/PoseStamped),",
        f"# frame {frame}, positions in metres (world units: {units}), orientation a yaw about z facing along the path",
        "# (the plan's heading at a pick-up or drop-off, and while a keep_clear load is held).",
        "poses:" if steps else "poses: []",
    ]
    for w, tasks in steps:
        turn = yaw[w["k"]] % 360
        half = math.radians(turn - 360 if turn > 180 else turn) / 2  # in (-180, 180]: w >= 0, the usual sign
        what = w["primitive"] + ("" if w["object"] is None else f" object {w['object']}")
        lines += [
            f"  # k={w['k']} {what}" + (f"; task {', '.join(tasks)}" if tasks else ""),
            f"  - header: {{frame_id: {frame_text}}}",
            "    pose:",
            f"      position: {{x: {_num(w['x'] * scale)}, y: {_num(w['y'] * scale)}, z: 0.0}}",
            f"      orientation: {{x: 0.0, y: 0.0, z: {_num(math.sin(half))}, w: {_num(math.cos(half))}}}",
        ]
    return "\n".join(lines) + "\n"
