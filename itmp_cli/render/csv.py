"""One CSV row per waypoint (docs/output.md)."""

from __future__ import annotations

import csv
import io
from typing import Any


def render_csv(plan: dict[str, Any]) -> str:
    ids = sorted({j for w in plan["waypoints"] for j in w["objects"]}, key=int)
    header = ["k", "primitive", "object", "target_x", "target_y", "x", "y", "theta", "carrying"]
    header += [f"obj_{j}_{axis}" for j in ids for axis in ("x", "y")]
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    blank = lambda v: "" if v is None else v  # noqa: E731
    for w in plan["waypoints"]:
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
        writer.writerow(row)
    return out.getvalue()
