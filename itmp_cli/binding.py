"""The mission's names bound to the world's (docs/semantics.md): objects called by name turned into ids,
and every object, location, region and robot the mission names found in the world, or a SpecError
pointing into the spec text with a did-you-mean. Runs before any other stage sees the mission."""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import replace

from .errors import SourceLocation, SpecError
from .spec import ast
from .spec.parser import closest
from .spec.robots import unqualified
from .world import HOME, World


def _locate(text: str, path: str, word: str) -> SourceLocation:
    """Where ``word`` first appears in the spec text, for a caret under it."""
    lines = text.splitlines() or [""]
    pattern = re.compile(rf"(?<![A-Za-z0-9_]){re.escape(word)}(?![A-Za-z0-9_])")
    for number, line in enumerate(lines, start=1):
        match = pattern.search(line.split("#", 1)[0])
        if match:
            return SourceLocation(path, number, match.start() + 1, line)
    return SourceLocation(path, 1, 1, lines[0])


def name_objects(mission: ast.Mission, world: World) -> ast.Mission:
    """The mission with every object name (``PickUp[box]``) replaced by the object's id, so that every
    stage after this one knows objects by id; an unknown name is a SpecError with a did-you-mean."""
    ids = {o.name: o.id for o in world.objects if o.name is not None}

    def resolve(obj: int | str | None) -> int | None:
        if obj is None or isinstance(obj, int):
            return obj
        if obj not in ids:
            known = ", ".join(sorted(ids)) or "none has a name"
            hint = _name_hint(obj, ids, (), "")
            raise SpecError(
                f"unknown object '{obj}'{hint} (the world's object names: {known})", _locate(mission.text, mission.source, obj)
            )
        return ids[obj]

    def term(t: ast.LinTerm) -> ast.LinTerm:
        coefs: dict[ast.Shifted, float] = {}
        for s, c in t.coefs:
            key = replace(s, var=replace(s.var, obj=resolve(s.var.obj)))
            coefs[key] = coefs.get(key, 0.0) + c
        return ast.LinTerm.of(coefs, t.const)

    def node(f: ast.Formula) -> ast.Formula:
        match f:
            case ast.PickUp() | ast.DropOff() | ast.Carrying():
                return replace(f, obj=resolve(f.obj))
            case ast.Relation(lhs, _, rhs):
                return replace(f, lhs=term(lhs), rhs=term(rhs))
            case ast.Unary(arg):
                return replace(f, arg=node(arg))
            case ast.Binary(left, right):
                return replace(f, left=node(left), right=node(right))
        return f

    if not any(isinstance(getattr(n, "obj", None), str) for n in mission.formula.walk()) and not any(
        isinstance(s.var.obj, str)
        for n in mission.formula.walk()
        if isinstance(n, ast.Relation)
        for s, _ in n.lhs.coefs + n.rhs.coefs
    ):
        return mission
    return replace(mission, formula=node(mission.formula))


def resolved(mission: ast.Mission, world: World) -> ast.Mission:
    """The mission as every later stage takes it: objects by id (name_objects), and every name it uses
    in the world (check_references raises otherwise)."""
    mission = name_objects(mission, world)
    check_references(mission, world, mission.text)
    return mission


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
    ids = [r.name for r in world.robots]
    for name in sorted(mission.robots() - set(ids)):
        meant = closest(name, ids)
        hint = "" if meant is None else f"; did you mean '{meant}'?"
        raise SpecError(
            f"unknown robot '{name}'{hint} (the world's robots: {', '.join(ids)})", _locate(text, mission.source, name)
        )
    if len(ids) > 1:
        for atom in sorted(unqualified(mission.formula)):
            word = re.match(r"[A-Za-z_]+", atom).group(0)
            raise SpecError(
                f"'{atom}' does not say which robot it is about, and the world has several ({', '.join(ids)}): write "
                f"{atom}@{ids[0]}, or put it on a line '{ids[0]}: ...' whose atoms are {ids[0]}'s",
                _locate(text, mission.source, word),
            )


def _name_hint(name: str, known: Iterable[str], other_kind: Iterable[str], as_other: str) -> str:
    """A did-you-mean for a name the world lacks: one of its kind, or the same name of the other kind."""
    if name in other_kind:
        return f": '{name}' is {as_other}"
    meant = closest(name, known)
    return "" if meant is None else f"; did you mean '{meant}'?"
