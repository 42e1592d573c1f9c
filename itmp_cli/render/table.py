"""The waypoint table, like the slides' result pages, drawn with rich."""

from __future__ import annotations

from typing import Any

from rich.table import Table

from ..plan import Primitive, robots_of
from ..spec.format import format_number, format_point
from .console import plain_text
from .waiting import waits


def _primitive(w: dict[str, Any]) -> str:
    name = w["primitive"]
    if w["object"] is not None:
        name += f"[{w['object']}]"
    if w["primitive"] == Primitive.DROPOFF:
        name += f" at {format_point(w['target'])}"
    return name


def _objective(objective: dict[str, Any]) -> str:
    text = f"{objective['kind']} = {format_number(objective['value'])}"
    values = objective.get("values", {})
    if len(values) > 1:  # a sequence: every criterion, in its order
        text += " (" + ", ".join(f"{k} {format_number(values[k])}" for k in objective["kind"].split(",")) + ")"
    if "gap" in objective:
        text += f" (gap {objective['gap']:.4%} after {objective['rounds']} rounds)"
    return text


MEETS = 1e-6
"""Relative slack within which a plan's value meets its lower bound (as the planner's)."""


def _status(plan: dict[str, Any]) -> str:
    """The status in plain words: for which horizons the plan is optimal."""
    if plan.get("optimality") == "global":
        return "optimal (global: no horizon holds a better plan)"
    if plan.get("optimality") == "horizon":
        return f"optimal for horizon {plan['horizon']} only: a larger horizon may hold a better plan"
    return plan["status"]


def _bound(plan: dict[str, Any]) -> str | None:
    """The lower bound where it says something: met by the plan (the proof), or the gap it leaves to a
    plan not proven global (unproven, or optimal for its horizon only: a fleet's gap). A Euclidean
    refinement shows its gap in the objective line already."""
    objective = plan["objective"]
    bound, value = objective.get("bound"), objective["value"]
    if bound is None or "gap" in objective:
        return None
    if value <= bound + MEETS * max(1.0, abs(bound)):
        return f"{format_number(bound)}: the plan meets this lower bound, which proves it optimal"
    if plan.get("optimality") != "global" and value > 0:
        return f"{format_number(bound)}: no plan of any horizon is shorter (gap {(value - bound) / value:.1%})"
    return None


def _solver(solver: dict[str, Any]) -> str:
    if not solver.get("used", True):
        name = "none" if solver.get("chosen_by") == "auto" else solver["name"]
        return f"{name} (not needed: the exact-geometry plan meets the bound)"
    return solver["name"] + (" (chosen by auto)" if solver.get("chosen_by") == "auto" else "")


def _rows(waypoints: list[dict[str, Any]]) -> list[tuple[dict[str, Any], str]]:
    """Each waypoint with its k, the trailing Stay steps folded into one row ``8–40``: they repeat
    the last state (JSON and CSV keep every row, for machines). With several robots another robot may
    move an object while this one stays: a Stay that sees the objects change is a row of its own."""
    last = max(
        (
            i
            for i, w in enumerate(waypoints)
            if w["primitive"] != Primitive.STAY or (i > 0 and w["objects"] != waypoints[i - 1]["objects"])
        ),
        default=0,
    )
    rows = [(w, str(w["k"])) for w in waypoints[: last + 1]]
    tail = waypoints[last + 1 :]
    if len(tail) == 1:
        rows.append((tail[0], str(tail[0]["k"])))
    elif tail:
        rows.append((tail[0], f"{tail[0]['k']}–{tail[-1]['k']}"))
    return rows


def render_table(plan: dict[str, Any]) -> str:
    """One table of waypoints per robot (one table in a one-robot world), then the summary."""
    robots = robots_of(plan)
    if len(robots) == 1:
        tables = [_table("Waypoints", robots[0][1], set())]
    else:
        tables = [_table(f"Waypoints of robot {name}", ws, waits(ws, [o for n, o in robots if n != name])) for name, ws in robots]
    summary = [
        ("objective", _objective(plan["objective"])),
        ("status", _status(plan)),
        *([("bound", bound)] if (bound := _bound(plan)) is not None else []),
        ("solver", _solver(plan["solver"])),
        ("horizon", str(plan["horizon"])),
        ("verified", "yes" if plan.get("verified") else "no"),
        ("tasks", tasks_text(plan["tasks"])),
        *_success(plan.get("success")),
    ]
    if "build_ms" in plan["solver"]:
        summary.append(("time", f"build {plan['solver']['build_ms']:.1f} ms, solve {plan['solver']['solve_ms']:.1f} ms"))
    width = max(len(k) for k, _ in summary)
    lines = [line.rstrip() for table in tables for line in plain_text(table).splitlines()]
    lines += [f"{k.ljust(width)}  {v}" for k, v in summary]
    return "\n".join(lines) + "\n"


def tasks_text(tasks: list[dict[str, Any]]) -> str:
    """The tasks line: each event once, a task that holds at consecutive instants as one range
    (``GoTo(east)@r1 @ 3–5``, a robot staying where it arrived), in the order of their first instants."""
    runs: list[list[Any]] = []
    latest: dict[str, list[Any]] = {}
    for t in tasks:  # sorted by instant
        run = latest.get(t["task"])
        if run is not None and run[2] == t["k"] - 1:
            run[2] = t["k"]
            continue
        latest[t["task"]] = run = [t["task"], t["k"], t["k"]]
        runs.append(run)
    return ", ".join(f"{task} @ {first}" + ("" if last == first else f"–{last}") for task, first, last in runs) or "none"


def _success(success: dict[str, Any] | None) -> list[tuple[str, str]]:
    """The chance of success and its parts, then one line per contingency (worlds with doors or a deadline)."""
    if success is None:
        return []
    parts = [f"{d['name']} open {d['p_open']:.0%}" for d in success["doors"]]
    if success["deadline"] is not None:
        dl = success["deadline"]
        parts.append(
            f"deadline {format_number(dl['seconds'])} s met {dl['probability']:.2%} (length {format_number(dl['length'])})"
        )
    text = f"{success['probability']:.2%} as planned" + (f" ({', '.join(parts)})" if parts else "")
    if "with_fallbacks" in success:
        text += f"; {success['with_fallbacks']:.2%} with the fallbacks"
    rows = [("success", text)]
    for c in success.get("contingencies", []):
        if c["plan"] == "none":
            rows.append(("if closed", f"{c['door']} (seen at k={c['from_k']}): {c.get('reason', 'no plan avoids it')}"))
            continue
        route = " -> ".join(format_point((w["x"], w["y"])) for i, w in enumerate(c["plan"]) if i == 0 or w["primitive"] == "GoTo")
        rows.append(("if closed", f"{c['door']} (seen at k={c['from_k']}): {route}, then succeeds {c['probability']:.2%}"))
    return rows


def _table(title: str, waypoints: list[dict[str, Any]], waiting: set[int]) -> Table:
    """The waypoints of one robot; a step at an instant of ``waits`` reads ``Stay (waits)``."""
    table = Table(title=title, title_justify="left")
    for header, justify in (
        ("k", "right"),
        ("primitive", "left"),
        ("x", "right"),
        ("y", "right"),
        ("θ", "right"),
        ("carrying", "right"),
        ("objects", "left"),
    ):
        table.add_column(header, justify=justify)
    for w, k in _rows(waypoints):
        objects = " ".join(f"{j}:{format_point(p)}" for j, p in sorted(w["objects"].items(), key=lambda t: int(t[0])))
        table.add_row(
            k,
            _primitive(w) + (" (waits)" if w["k"] in waiting else ""),
            format_number(w["x"]),
            format_number(w["y"]),
            format_number(w["theta"]),
            "" if w["carrying"] is None else str(w["carrying"]),
            objects,
        )
    return table
