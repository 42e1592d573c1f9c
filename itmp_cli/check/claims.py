"""What a plan says about itself, held against its waypoints: the objective's values, the horizon and the
bound, the list of tasks, and the chance of success with its deadline and fallbacks (docs/output.md), each
recomputed from the waypoints and the world."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from ..plan import Objective, Primitive
from ..spec import ast
from ..spec.format import format_number
from ..world import Pt, World
from .chance import Crossing, as_planned, continuation, continuations, crossings, fallback_chance, p_open, with_fallbacks
from .formula import tasks_on
from .trace import TOLERANCE, Trace, Violation, close

CHANCE_TOLERANCE = 2e-6
"""How far a reported probability (printed to 6 decimals) may be from the one the waypoints give."""

Judge = Callable[[ast.Formula, World, dict], list[Violation]]
"""How a fallback is judged as a plan of its own (check/verify.py, verify_plan)."""


def check_report(formula: ast.Formula, world: World, trace: Trace, plan: dict, judge: Judge) -> list[Violation]:
    """Every way what the plan reports differs from what its waypoints give, unsorted."""
    return [
        *_check_objective(trace, world),
        *_check_success(world, trace, plan.get("success")),
        *_check_contingencies(formula, world, trace, plan, judge),
        *_check_claims(trace),
        *_check_task_list(formula, world, trace, plan.get("tasks")),
    ]


def criterion(trace: Trace, kind: str, world: World | None = None) -> float:
    """A criterion's value over all robots: lengths and GoTo steps summed, the makespan the last step in
    which some robot does anything but Stay, the exact chance of success (one robot)."""
    steps = [pair for states in trace.robots.values() for pair in zip(states, states[1:])]
    if kind == Objective.SUCCESS:
        if world is None or len(trace.robots) > 1:
            return 1.0
        return as_planned(world, [s.position for s in next(iter(trace.robots.values()))])["probability"]
    if kind == Objective.MANHATTAN:
        return math.fsum(abs(b.x - a.x) + abs(b.y - a.y) for a, b in steps)
    if kind == Objective.EUCLIDEAN:
        return math.fsum(math.hypot(b.x - a.x, b.y - a.y) for a, b in steps)
    if kind == Objective.WAYPOINTS:
        return float(sum(1 for _, b in steps if b.primitive == Primitive.GOTO))
    if kind == Objective.MAKESPAN:
        return float(max((b.k for _, b in steps if b.primitive != Primitive.STAY), default=0))
    return 0.0


def _check_objective(trace: Trace, world: World) -> list[Violation]:
    found = []
    for kind, reported in sorted(trace.objective_values.items()):
        actual = criterion(trace, kind, world)
        slack = CHANCE_TOLERANCE if kind == Objective.SUCCESS else TOLERANCE * (trace.horizon + 1)
        if abs(reported - actual) > slack:
            found.append(
                Violation(
                    -1,
                    "objective",
                    f"the plan reports {kind} {format_number(reported)} but its waypoints give {format_number(round(actual, 3))}",
                )
            )
    return found


def _check_claims(trace: Trace) -> list[Violation]:
    """What the plan says about itself (horizon, bound, optimality) must agree with its waypoints."""
    found = []
    claims, slack = trace.claims, TOLERANCE * (trace.horizon + 1)
    if "horizon" in claims and claims["horizon"] != trace.horizon:
        found.append(
            Violation(
                -1,
                "claims",
                f"the plan says horizon {claims['horizon']} but has {trace.horizon + 1} waypoints (0..{trace.horizon})",
            )
        )
    if "bound" not in claims or trace.objective_kind is None:
        return found
    first = trace.objective_kind.split(",")[0]
    actual, bound = criterion(trace, first), claims["bound"]
    if actual < bound - slack:
        found.append(
            Violation(
                -1,
                "claims",
                f"the plan says no plan has {first} below {format_number(bound)}, but its own is "
                f"{format_number(round(actual, 3))}",
            )
        )
    # "global" above the bound is no contradiction: the horizon search may prove it by covering the
    # formula's temporal reach (planning/search.py), which the waypoints cannot show.
    return found


CONTINGENCY_KEYS = ("door", "from_k", "plan", "probability", "reason")
SUCCESS_KEYS = ("probability", "doors", "deadline", "contingencies", "with_fallbacks")
"""The fields of a plan's ``success``; each is recomputed from the waypoints and the world."""


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check_success(world: World, trace: Trace, reported: Any) -> list[Violation]:
    """A plan's ``success``, when present, must be what its waypoints give in the world: the doors it
    crosses (name, step, chance of each), the deadline (seconds, length, chance), the probability."""
    if reported is None or len(trace.robots) > 1:
        return []
    if not isinstance(reported, dict):
        return [Violation(-1, "success", "success must be an object {probability, doors, deadline, ...}")]
    points = [s.position for s in next(iter(trace.robots.values()))]
    actual = as_planned(world, points)
    found = [Violation(-1, "success", f"success.{key}: unknown field") for key in sorted(set(reported) - set(SUCCESS_KEYS))]
    doors = reported.get("doors")
    listed = [d.get("name") if isinstance(d, dict) else d for d in doors] if isinstance(doors, list) else doors
    crossed = [d["name"] for d in actual["doors"]]
    if listed != crossed:
        found.append(
            Violation(
                -1, "success", f"the plan says it crosses doors {listed or 'none'} but its waypoints cross {crossed or 'none'}"
            )
        )
    else:
        for i, (door, expected) in enumerate(zip(doors, actual["doors"])):
            for key in ("k", "p_open"):
                if door.get(key) != expected[key]:
                    found.append(
                        Violation(
                            -1,
                            "success",
                            f"success.doors[{i}].{key} is {door.get(key)!r} but {expected['name']} gives {expected[key]!r}",
                        )
                    )
    if "deadline" in reported:
        found.extend(_check_deadline(reported["deadline"], actual["deadline"], trace.horizon))
    else:
        found.append(Violation(-1, "success", "success.deadline is missing (null where the world has no deadline)"))
    probability = reported.get("probability")
    if not _is_number(probability):
        found.append(Violation(-1, "success", f"success.probability must be a number, got {probability!r}"))
    elif abs(probability - actual["probability"]) > CHANCE_TOLERANCE:
        found.append(
            Violation(
                -1,
                "success",
                f"the plan reports the chance of success {probability:g} but its waypoints give {actual['probability']:g}",
            )
        )
    return found


def _check_deadline(reported: Any, actual: dict | None, horizon: int) -> list[Violation]:
    """``success.deadline``: null without a deadline, else the world's seconds, the path's Manhattan length
    and the chance of meeting it."""
    if actual is None:
        if reported is None:
            return []
        return [Violation(-1, "success", f"success.deadline must be null: the world has no deadline, got {reported!r}")]
    if not isinstance(reported, dict):
        return [Violation(-1, "success", f"success.deadline must be {{seconds, length, probability}}, got {reported!r}")]
    found = [Violation(-1, "success", f"success.deadline.{key}: unknown field") for key in sorted(set(reported) - set(actual))]
    slack = {"seconds": 0.0, "length": TOLERANCE * (horizon + 1), "probability": CHANCE_TOLERANCE}
    for key, expected in actual.items():
        value = reported.get(key)
        if not _is_number(value) or abs(value - expected) > slack[key]:
            what = {"seconds": "the world's deadline is", "length": "the waypoints' length is", "probability": "it is met"}
            found.append(Violation(-1, "success", f"success.deadline.{key} is {value!r} but {what[key]} {expected:g}"))
    return found


def _check_contingencies(formula: ast.Formula, world: World, trace: Trace, plan: dict, judge: Judge) -> list[Violation]:
    """Each fallback of ``success.contingencies`` is judged like a plan: it continues the plan from the
    approach to its door, and with that door closed (and the doors passed before it known open) it is a
    valid plan of the mission; its chance, the chance with the fallbacks and the deadline's part are the
    ones the waypoints give."""
    reported = plan.get("success")
    if not isinstance(reported, dict) or len(trace.robots) > 1:
        return []
    entries = reported.get("contingencies")
    if entries is None:
        return []
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        return [Violation(-1, "success", "success.contingencies must be a list of {door, from_k, plan, probability}")]
    points = [s.position for s in trace.states]
    crossed = {c.door: c for c in crossings(world, points)}
    found: list[Violation] = []
    expected = [c.door for c in crossed.values() if p_open(world, c.door) < 1]
    if [e.get("door") for e in entries] != expected:
        found.append(
            Violation(
                -1,
                "success",
                f"success.contingencies names doors {[e.get('door') for e in entries]} but the plan may find "
                f"{expected or 'none'} closed, in that order",
            )
        )
    for entry in entries:
        found.extend(_check_fallback(formula, world, plan, points, crossed, entry, judge))
    if found or "with_fallbacks" not in reported:
        return found
    total = with_fallbacks(world, points, continuations(plan))
    if not isinstance(reported["with_fallbacks"], (int, float)) or abs(reported["with_fallbacks"] - total) > CHANCE_TOLERANCE:
        found.append(
            Violation(-1, "success", f"with its fallbacks the plan succeeds {total:g}, not {reported['with_fallbacks']!r}")
        )
    return found


def _check_fallback(
    formula: ast.Formula, world: World, plan: dict, points: list[Pt], crossed: dict[str, Crossing], entry: dict, judge: Judge
) -> list[Violation]:
    """One entry of ``success.contingencies``: its fields, its door and instant, its fallback, its chance."""
    found = [
        Violation(-1, "success", f"success.contingencies: unknown field {key!r}")
        for key in sorted(set(entry) - set(CONTINGENCY_KEYS))
    ]
    door = entry.get("door")
    if door not in crossed or entry.get("from_k") != crossed[door].k - 1:
        return [*found, Violation(-1, "success", f"a contingency for door {door!r} that the plan does not cross at its from_k")]
    fallback = entry.get("plan")
    if "reason" in entry and (fallback != "none" or not isinstance(entry["reason"], str)):
        found.append(
            Violation(-1, "success", f"the contingency for door {door!r}: a reason is text, given only with plan 'none'")
        )
    if fallback != "none":
        fault = _fallback_fault(formula, world, plan, points, crossed, entry, judge)
        if fault is not None:
            return [*found, Violation(-1, "success", f"the fallback for a closed {door} is no plan with {door} closed: {fault}")]
    chance = fallback_chance(world, points, crossed[door], continuation(entry))
    if not isinstance(entry.get("probability"), (int, float)) or abs(entry["probability"] - chance) > CHANCE_TOLERANCE:
        found.append(
            Violation(-1, "success", f"the fallback for a closed {door} succeeds {chance:g}, not {entry.get('probability')!r}")
        )
    return found


def _fallback_fault(
    formula: ast.Formula, world: World, plan: dict, points: list[Pt], crossed: dict[str, Crossing], entry: dict, judge: Judge
) -> str | None:
    """Why the contingency's fallback is no plan of the mission with its door closed, or None: the plan up to
    the approach instant, then the fallback, judged in the world with the door closed and the doors passed
    before it open; and the fallback starts where the plan is at that instant."""
    door, fallback = entry["door"], entry.get("plan")
    approach = crossed[door].k - 1
    continued = list(plan["waypoints"][:approach]) + list(fallback if isinstance(fallback, list) else [])
    passed = {c.door for c in crossed.values() if (c.k, c.t) < (crossed[door].k, crossed[door].t)}
    try:
        closed = world.with_doors_closed({door}, passed)
        problems = judge(
            formula,
            closed,
            {"horizon": len(continued) - 1, "objective": {"kind": "feasible", "value": 0.0}, "waypoints": continued},
        )
    except (ValueError, TypeError, KeyError) as e:
        problems = [Violation(-1, "success", str(e))]
    first = fallback[0] if isinstance(fallback, list) and fallback and isinstance(fallback[0], dict) else {}
    at = (first.get("x"), first.get("y"))
    starts_there = all(isinstance(v, (int, float)) for v in at) and close(at, points[approach])
    if problems or not starts_there:
        return "; ".join(str(v) for v in problems[:3]) or "it does not start where the plan is at its from_k"
    return None


def _check_task_list(formula: ast.Formula, world: World, trace: Trace, reported: Any) -> list[Violation]:
    """A plan's ``tasks`` list, when present, must be exactly the instants at which its tasks hold."""
    if reported is None:
        return []
    expected = [{"task": task, "k": k} for k, task in tasks_on(formula, trace, world)]
    if reported == expected:
        return []
    listed = ", ".join(f"{t['task']} @ {t['k']}" for t in expected) or "none"
    return [Violation(-1, "tasks", f"the plan's tasks list differs from the instants at which its tasks hold ({listed})")]
