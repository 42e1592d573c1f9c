"""The exact chance of success of a plan, from its waypoints alone (docs/semantics.md, "Doors and the chance
of success"): which doors its steps cross (the exact segment test, as for obstacles), how long it is, and
what that gives with and without its fallbacks. Shares nothing with the encoder's linearisation."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from ..world import Pt, World
from .segments import segment_entry
from .trace import TOLERANCE


@dataclass(frozen=True)
class Crossing:
    """The first time a plan's path crosses a door: in the step ending at instant ``k``, at parameter ``t``
    of that step (0 at its start)."""

    door: str
    k: int
    t: float


def crossings(world: World, points: Sequence[Pt], first_k: int = 0) -> list[Crossing]:
    """Each door the path crosses (its interior inflated by the clearance, shrunk by τ: a step may graze it
    by τ without crossing it), at its first crossing, in the order the path meets them; ``first_k`` is the
    instant of ``points[0]``."""
    found: dict[str, Crossing] = {}
    for door, rect in world.inflated_doors():
        lo, hi = (rect.x.lo + TOLERANCE, rect.y.lo + TOLERANCE), (rect.x.hi - TOLERANCE, rect.y.hi - TOLERANCE)
        for i, (a, b) in enumerate(zip(points, points[1:])):
            t = segment_entry(a, b, lo, hi)
            if t is not None:
                found[door.name] = Crossing(door.name, first_k + i + 1, t)
                break
    return sorted(found.values(), key=lambda c: (c.k, c.t, c.door))


def length(points: Sequence[Pt]) -> float:
    """The path's Manhattan length, which the travel time is measured by (docs/semantics.md): the length the
    planner minimises, never shorter than the straight line, so the deadline's chance is never overstated."""
    return math.fsum(abs(b[0] - a[0]) + abs(b[1] - a[1]) for a, b in zip(points, points[1:]))


def deadline_chance(world: World, travelled: float) -> float:
    """P(the mission's travel takes at most the deadline) = P(speed ≥ length / deadline); 1 without a deadline."""
    speed = world.robots[0].speed
    if world.deadline is None or speed is None:
        return 1.0
    return speed.p_at_least(travelled / world.deadline)


def p_open(world: World, door: str) -> float:
    return next(d.p_open for d in world.doors if d.name == door)


def as_planned(world: World, points: Sequence[Pt]) -> dict:
    """The chance that the plan succeeds as it is: every door it crosses open, and the deadline met."""
    crossed = crossings(world, points)
    travelled = length(points)
    doors = math.prod(p_open(world, c.door) for c in crossed)
    deadline = deadline_chance(world, travelled)
    return {
        "probability": round(doors * deadline, 6),
        "doors": [{"name": c.door, "k": c.k, "p_open": p_open(world, c.door)} for c in crossed],
        "deadline": None
        if world.deadline is None
        else {"seconds": world.deadline, "length": round(travelled, 3), "probability": round(deadline, 6)},
    }


def fallback_chance(world: World, points: Sequence[Pt], crossing: Crossing, continuation: Sequence[Pt] | None) -> float:
    """The chance that the fallback for ``crossing`` succeeds once it is needed: the doors it crosses that the
    plan has not passed before (those are known open) open, and the whole travel (the plan up to the
    approach instant, then the fallback) within the deadline."""
    if continuation is None:
        return 0.0
    passed = {c.door for c in crossings(world, points) if (c.k, c.t) < (crossing.k, crossing.t)}
    approach = crossing.k - 1
    doors = math.prod(
        p_open(world, c.door) for c in crossings(world, continuation, approach) if c.door not in passed | {crossing.door}
    )
    return doors * deadline_chance(world, length(points[: approach + 1]) + length(continuation))


def with_fallbacks(world: World, points: Sequence[Pt], continuations: dict[str, Sequence[Pt] | None]) -> float:
    """The chance that the mission is done in time when the robot follows the plan and, at the first door it
    finds closed, that door's fallback (one level: a closed door on the fallback fails the mission). The
    cases "the first closed door is the i-th crossed" are disjoint, and doors are independent."""
    crossed = crossings(world, points)
    total, before = 0.0, 1.0
    for c in crossed:
        p = p_open(world, c.door)
        total += before * (1 - p) * fallback_chance(world, points, c, continuations.get(c.door))
        before *= p
    return total + before * deadline_chance(world, length(points))


def continuation(contingency: dict) -> list[Pt] | None:
    """The path of one entry of a plan's JSON ``success.contingencies`` from its door's approach instant;
    None for ``plan: "none"`` (no fallback)."""
    fallback = contingency.get("plan")
    return None if fallback == "none" else [(float(w["x"]), float(w["y"])) for w in fallback]


def continuations(plan: dict) -> dict[str, list[Pt] | None]:
    """Each door's fallback path, read from a plan's JSON form: what with_fallbacks and the simulation follow."""
    return {c["door"]: continuation(c) for c in (plan.get("success") or {}).get("contingencies") or []}
