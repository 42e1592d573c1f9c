"""How often a mission lets each object be picked up (docs/semantics.md, "Objects move when the mission asks").

An object is moved only by the pick-ups the mission asks for. Named by p ``PickUp[j]`` atoms and d
``DropOff[j, ...]`` atoms, it may be picked up max(p, d, 1) times; named only by ``carrying[j]`` or a term
``obj[j].x``, once; named by nothing, never. A world's ``movable: true`` lifts the limit for one object:
the encoder, the exact geometry and the checker apply that flag themselves.
"""

from __future__ import annotations

from collections import Counter

from . import ast


def pickup_limits(formula: ast.Formula) -> dict[int | str, int]:
    """The most pick-ups of each object the formula names; an object absent from the result may not be
    picked up at all. Occurrences are counted as written: ``F PickUp[1] & G (PickUp[1] -> ...)`` is two."""
    pickups: Counter[int | str] = Counter()
    drops: Counter[int | str] = Counter()
    named: set[int | str] = set()
    for node in formula.walk():
        match node:
            case ast.PickUp(obj):
                pickups[obj] += 1
            case ast.DropOff(obj):
                drops[obj] += 1
            case ast.Carrying(obj):
                named.add(obj)
            case ast.Relation(lhs, _, rhs):
                named.update(v.var.obj for v, _ in lhs.coefs + rhs.coefs if v.var.obj is not None)
    named.update(pickups, drops)
    return {obj: max(pickups[obj], drops[obj], 1) for obj in named}
