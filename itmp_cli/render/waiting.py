"""Where a robot of a plan of several waits for the others: the table's ``(waits)``, the picture's rings."""

from __future__ import annotations

from typing import Any

from ..plan import HANDLING


def _moves(waypoints: list[dict[str, Any]]) -> set[int]:
    """The instants k whose step k moves the robot."""
    return {b["k"] for a, b in zip(waypoints, waypoints[1:]) if (a["x"], a["y"]) != (b["x"], b["y"])}


def waits(waypoints: list[dict[str, Any]], others: list[list[dict[str, Any]]]) -> set[int]:
    """The instants k at which a robot ends a step that leaves it where it was (a Stay, or a GoTo that goes
    nowhere; not a pick-up or drop-off) while another robot moves, before its own last move: it waits."""
    mine = _moves(waypoints)
    last = max(mine, default=0)
    moving = set().union(*(_moves(ws) for ws in others)) if others else set()
    return {
        w["k"]
        for w in waypoints[1:]
        if w["k"] < last and w["k"] not in mine and w["k"] in moving and w["primitive"] not in HANDLING
    }
