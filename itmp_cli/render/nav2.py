"""The plan as ROS 2 poses: the goal of nav2's FollowWaypoints action, a list of geometry_msgs/PoseStamped.

The text holds only the message's own fields, since ROS's message readers (``ros2 action send_goal``,
``rosidl_runtime_py.set_message_fields``) refuse any other; the step and its task go in a comment above
each pose (docs/output.md).
"""

from __future__ import annotations

import math
import re
from typing import Any

from ..plan import Primitive, robots_of

UNITS = {"m": 1.0, "mm": 0.001}
"""World unit → metres per unit: ROS positions are in metres."""
DECIMALS = 6
_PLAIN = re.compile(r"[A-Za-z0-9_/.-]+")


def _num(value: float) -> str:
    r = round(value, DECIMALS)
    return repr(0.0 if r == 0 else r)


def pose_steps(plan: dict[str, Any]) -> list[tuple[dict[str, Any], list[str]]]:
    """The waypoints that become poses, each with its tasks: every GoTo end and every task instant."""
    tasks: dict[int, list[str]] = {}
    for t in plan["tasks"]:
        tasks.setdefault(t["k"], []).append(t["task"])
    moves = (Primitive.GOTO, Primitive.PICKUP, Primitive.DROPOFF)
    [(_, waypoints)] = robots_of(plan)  # one robot: render() refuses a plan of several
    return [(w, tasks.get(w["k"], [])) for w in waypoints if w["k"] > 0 and (w["primitive"] in moves or w["k"] in tasks)]


def render_nav2(plan: dict[str, Any], frame: str = "map", units: str = "m") -> str:
    """YAML of ``poses:``, positions in metres (world coordinates times the unit's metres), yaw from θ."""
    scale = UNITS[units]
    frame_text = frame if _PLAIN.fullmatch(frame) else '"' + frame.replace("\\", "\\\\").replace('"', '\\"') + '"'
    steps = pose_steps(plan)
    lines = [
        f"# itmp plan for nav2: {len(steps)} poses (nav2_msgs/action/FollowWaypoints goal, geometry_msgs/PoseStamped),",
        f"# frame {frame}, positions in metres (world units: {units}), orientation the heading theta as a yaw about z.",
        "poses:" if steps else "poses: []",
    ]
    for w, tasks in steps:
        half = math.radians(w["theta"]) / 2
        what = w["primitive"] + ("" if w["object"] is None else f" object {w['object']}")
        lines += [
            f"  # k={w['k']} {what}" + (f"; task {', '.join(tasks)}" if tasks else ""),
            f"  - header: {{frame_id: {frame_text}}}",
            "    pose:",
            f"      position: {{x: {_num(w['x'] * scale)}, y: {_num(w['y'] * scale)}, z: 0.0}}",
            f"      orientation: {{x: 0.0, y: 0.0, z: {_num(math.sin(half))}, w: {_num(math.cos(half))}}}",
        ]
    return "\n".join(lines) + "\n"
