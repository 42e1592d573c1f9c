"""One CSV row per waypoint (docs/output.md)."""

from __future__ import annotations

import csv
import io
from typing import Any

from ..plan import robots_of


def render_csv(plan: dict[str, Any]) -> str:
    """One row per waypoint; with several robots a first column ``robot``, robot after robot."""
    robots = robots_of(plan)
    several = len(robots) > 1
    ids = sorted({j for _, ws in robots for w in ws for j in w["objects"]}, key=int)
    header = ["robot"] * several + ["k", "primitive", "object", "target_x", "target_y", "x", "y", "theta", "carrying"]
    header += [f"obj_{j}_{axis}" for j in ids for axis in ("x", "y")]
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    for robot, waypoints in robots:
        for w in waypoints:
            writer.writerow([robot] * several + _row(w, ids))
    return out.getvalue()


def _row(w: dict[str, Any], ids: list[str]) -> list[Any]:
    blank = lambda v: "" if v is None else v  # noqa: E731
    target = w["target"] or [None, None]
    row = [
        w["k"],
        w["primitive"],
        blank(w["object"]),
        blank(target[0]),
        blank(target[1]),
        w["x"],
        w["y"],
        w["theta"],
        blank(w["carrying"]),
    ]
    row += [w["objects"][j][axis] for j in ids for axis in (0, 1)]
    return row
