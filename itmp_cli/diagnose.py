"""Checks of a mission against its world that need no solver: references, warnings, cheap reasons for infeasibility."""

from __future__ import annotations

import re

from .errors import SourceLocation, SpecError
from .spec import ast
from .spec.format import format_formula
from .world import HOME, World, pose_offset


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
        raise SpecError(f"unknown location '{name}' (the world's locations: {have}, and home)", _locate(text, mission.source, name))
    for name in sorted(regions - set(world.regions)):
        have = ", ".join(sorted(world.regions)) or "none"
        raise SpecError(f"unknown region '{name}' (the world's regions: {have})", _locate(text, mission.source, name))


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


def _free(world: World, p: tuple[float, float]) -> str | None:
    """Why the robot's reference point cannot be at ``p``, or None."""
    if not world.workspace.contains(p):
        return "outside the workspace"
    for name, r in world.inflated_obstacles():
        if r.strictly_contains(p):
            return f"inside obstacle '{name}' (inflated by the clearance {world.robot.clearance:g})"
    return None


def _poses_for(world: World, obj: int, target: tuple[float, float]) -> list[tuple[float, tuple[float, float], str | None]]:
    out = []
    for heading in world.object(obj).approach:
        dx, dy = pose_offset(world.robot.size, heading)
        pose = (target[0] - dx, target[1] - dy)
        out.append((heading, pose, _free(world, pose)))
    return out


def infeasibility_reasons(mission: ast.Mission, world: World) -> list[str]:
    """Cheap, certain reasons why tasks the mission asks for cannot be achieved."""
    reasons = []
    for node in sorted({n for n in mission.formula.walk() if isinstance(n, ast.Task)}, key=format_formula):
        text = format_formula(node)
        if isinstance(node, (ast.GoTo, ast.GoHome)):
            p = world.robot.home_point if isinstance(node, ast.GoHome) else world.point(_target(node.target))
            why = _free(world, p)
            if why:
                reasons.append(f"{text}: the point ({p[0]:g}, {p[1]:g}) is {why}")
            continue
        if isinstance(node, ast.PickUp):
            target = world.object(node.obj).position
        elif node.target is not None:
            target = world.point(_target(node.target))
        else:
            continue
        poses = _poses_for(world, node.obj, target)
        if all(why for _, _, why in poses):
            detail = "; ".join(f"facing {h:g}° at ({p[0]:g}, {p[1]:g}) is {why}" for h, p, why in poses)
            reasons.append(f"{text}: no pose in front of ({target[0]:g}, {target[1]:g}) is reachable: {detail}")
    return reasons


def _target(target: ast.Target) -> tuple[float, float] | str:
    return target if isinstance(target, str) else (target.x, target.y)
