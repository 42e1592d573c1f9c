"""The waypoint table, like the slides' result pages, drawn with rich."""

from __future__ import annotations

from typing import Any

from rich.table import Table

from ..plan import Primitive
from ..spec.format import format_number, format_point
from .console import plain_text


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


def _optimality(plan: dict[str, Any]) -> str:
    bound = plan["objective"].get("bound")
    if plan.get("optimality") == "global":
        return f" (global: meets the lower bound {format_number(bound)})"
    if plan.get("optimality") == "horizon":
        return f" (for horizon {plan['horizon']}" + (f"; lower bound {format_number(bound)})" if bound is not None else ")")
    return ""


def _solver(solver: dict[str, Any]) -> str:
    if not solver.get("used", True):
        name = "none" if solver.get("chosen_by") == "auto" else solver["name"]
        return f"{name} (not needed: the exact-geometry plan meets the bound)"
    return solver["name"] + (" (chosen by auto)" if solver.get("chosen_by") == "auto" else "")


def render_table(plan: dict[str, Any]) -> str:
    table = Table(title="Waypoints", title_justify="left")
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
    for w in plan["waypoints"]:
        objects = " ".join(f"{j}:{format_point(p)}" for j, p in sorted(w["objects"].items(), key=lambda t: int(t[0])))
        table.add_row(
            str(w["k"]),
            _primitive(w),
            format_number(w["x"]),
            format_number(w["y"]),
            format_number(w["theta"]),
            "" if w["carrying"] is None else str(w["carrying"]),
            objects,
        )
    summary = [
        ("objective", _objective(plan["objective"])),
        ("status", plan["status"] + _optimality(plan)),
        ("solver", _solver(plan["solver"])),
        ("horizon", str(plan["horizon"])),
        ("verified", "yes" if plan.get("verified") else "no"),
        ("tasks", ", ".join(f"{t['task']} @ {t['k']}" for t in plan["tasks"]) or "none"),
    ]
    if "build_ms" in plan["solver"]:
        summary.append(("time", f"build {plan['solver']['build_ms']:.1f} ms, solve {plan['solver']['solve_ms']:.1f} ms"))
    width = max(len(k) for k, _ in summary)
    lines = [line.rstrip() for line in plain_text(table).splitlines()]
    lines += [f"{k.ljust(width)}  {v}" for k, v in summary]
    return "\n".join(lines) + "\n"
