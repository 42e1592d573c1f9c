"""Checks of a mission against its world that need no solver: references, warnings, cheap reasons for infeasibility."""

from __future__ import annotations

import re
from collections.abc import Iterable

from ..errors import SourceLocation, SpecError
from ..oracle.geometry import manhattan_shortest_path
from ..spec import ast
from ..spec.format import format_formula, format_point
from ..spec.parser import closest
from ..world import HOME, World


def _locate(text: str, path: str, word: str) -> SourceLocation:
    """Where ``word`` first appears in the spec text, for a caret under it."""
    lines = text.splitlines() or [""]
    pattern = re.compile(rf"(?<![A-Za-z0-9_]){re.escape(word)}(?![A-Za-z0-9_])")
    for number, line in enumerate(lines, start=1):
        match = pattern.search(line.split("#", 1)[0])
        if match:
            return SourceLocation(path, number, match.start() + 1, line)
    return SourceLocation(path, 1, 1, lines[0])


def check_references(mission: ast.Mission, world: World, text: str) -> None:
    """Every object, location and region the mission names must exist in the world."""
    known_ids = {o.id for o in world.objects}
    for obj in sorted(mission.objects() - known_ids):
        have = ", ".join(str(i) for i in sorted(known_ids)) or "none"
        raise SpecError(f"object {obj} is not in the world (its objects: {have})", _locate(text, mission.source, str(obj)))
    locations, regions = mission.names()
    for name in sorted(locations - set(world.locations) - {HOME}):
        have = ", ".join(sorted(world.locations)) or "none"
        hint = _name_hint(name, [*world.locations, HOME], world.regions, f"a region: write in({name})")
        raise SpecError(
            f"unknown location '{name}'{hint} (the world's locations: {have}, and home)", _locate(text, mission.source, name)
        )
    for name in sorted(regions - set(world.regions)):
        have = ", ".join(sorted(world.regions)) or "none"
        hint = _name_hint(name, world.regions, world.locations, f"a location: write at({name})")
        raise SpecError(f"unknown region '{name}'{hint} (the world's regions: {have})", _locate(text, mission.source, name))


def _name_hint(name: str, known: Iterable[str], other_kind: Iterable[str], as_other: str) -> str:
    """A did-you-mean for a name the world lacks: one of its kind, or the same name of the other kind."""
    if name in other_kind:
        return f": '{name}' is {as_other}"
    meant = closest(name, known)
    return "" if meant is None else f"; did you mean '{meant}'?"


def warnings_for(mission: ast.Mission) -> list[str]:
    """Legal missions that are probably not what the user meant."""
    found = []
    if isinstance(mission.formula, ast.Task):
        text = format_formula(mission.formula)
        found.append(
            f"{mission.source}: the mission is the bare task '{text}', which would have to hold at instant 0, "
            f"before any step; did you mean 'F {text}'?"
        )
    return found


def _unreachable(world: World, p: tuple[float, float]) -> str | None:
    """Why the robot's reference point can never be at ``p``, or None."""
    if not world.workspace.contains(p):
        return "outside the workspace"
    obstacles = world.inflated_obstacles()
    for name, r in obstacles:
        if r.strictly_contains(p):
            return f"inside {world.describe_obstacle(name)} (inflated by the clearance {world.robot.clearance:g})"
    if manhattan_shortest_path(world.robot.start, p, world.workspace, [r for _, r in obstacles]) is None:
        return "walled off: no path from the start reaches it"
    return None


def infeasibility_reasons(mission: ast.Mission, world: World) -> list[str]:
    """Certain facts that explain a missing plan: tasks that can never complete, a bare task at the top."""
    reasons = []
    if isinstance(mission.formula, ast.Task):
        reasons.append("the mission is a bare task, which would have to hold at instant 0: write 'F ...'")
    for node in sorted({n for n in mission.formula.walk() if isinstance(n, ast.Task)}, key=format_formula):
        text = format_formula(node)
        if isinstance(node, (ast.GoTo, ast.GoHome)):
            p = world.robot.home_point if isinstance(node, ast.GoHome) else world.point(ast.place(node.target))
            why = _unreachable(world, p)
            if why:
                reasons.append(f"{text} can never complete: the point {format_point(p)} is {why}")
            continue
        if isinstance(node, ast.PickUp):
            target = world.object(node.obj).position
        elif node.target is not None:
            target = world.point(ast.place(node.target))
        else:
            continue
        poses = [(h, p, _unreachable(world, p)) for h, p in world.poses_in_front(node.obj, target)]
        if all(why for _, _, why in poses):
            detail = "; ".join(f"facing {h:g}° from {format_point(p)} is {why}" for h, p, why in poses)
            reasons.append(f"{text} can never complete: no pose in front of {format_point(target)} is reachable: {detail}")
    return reasons
