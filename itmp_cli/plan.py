"""Plans: the waypoint trace a solve produced, and its JSON form (docs/output.md)."""

from __future__ import annotations

import enum
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

DECIMALS = 3


class Primitive(enum.StrEnum):
    """The motion primitive of a step, as plans name it (the first waypoint is ``Start``)."""

    START = "Start"
    GOTO = "GoTo"
    PICKUP = "PickUp"
    DROPOFF = "DropOff"
    STAY = "Stay"


HANDLING = (Primitive.PICKUP, Primitive.DROPOFF)
"""The primitives that act on an object."""


class Objective(enum.StrEnum):
    """A criterion a plan can be optimised for (``objective.kind`` of a plan)."""

    MANHATTAN = "manhattan"
    EUCLIDEAN = "euclidean"
    WAYPOINTS = "waypoints"
    MAKESPAN = "makespan"
    SUCCESS = "success"
    """The chance that the plan succeeds as planned (doors open, deadline met): maximised."""
    FEASIBLE = "feasible"


FORMULATIONS = ("tight", "eager", "slides")
"""How the model is written (docs/encoding.md). ``tight`` (default): obstacles added lazily, only those
a plan runs into. ``eager``: every obstacle-step pair up front. ``slides``: eager, with the source
slides' one global big-M for every implication; kept selectable so the benchmarks show what each
improvement buys."""


def rounded(value: float) -> float:
    """Fixed rounding for output; never prints -0.0."""
    r = round(float(value), DECIMALS)
    return 0.0 if r == 0 else r


def manhattan_length(waypoints: Sequence[Waypoint]) -> float:
    """The Manhattan length of one robot's waypoints: what the Manhattan objective measures."""
    return math.fsum(abs(b.x - a.x) + abs(b.y - a.y) for a, b in zip(waypoints, waypoints[1:]))


@dataclass(frozen=True)
class Waypoint:
    k: int
    primitive: str
    """A ``Primitive``."""
    x: float
    y: float
    theta: float
    carrying: int | None
    objects: dict[int, tuple[float, float]]
    object: int | None = None
    target: tuple[float, float] | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "k": self.k,
            "primitive": self.primitive,
            "object": self.object,
            "target": None if self.target is None else [rounded(self.target[0]), rounded(self.target[1])],
            "x": rounded(self.x),
            "y": rounded(self.y),
            "theta": rounded(self.theta),
            "carrying": self.carrying,
            "objects": {str(j): [rounded(p[0]), rounded(p[1])] for j, p in sorted(self.objects.items())},
        }


@dataclass
class Plan:
    waypoints: list[Waypoint]
    """The robot's waypoints; with several robots, the first robot's (``robots`` has them all)."""
    status: str
    objective_kind: str
    objective_value: float
    solver: str
    solver_used: bool = True
    """False when exact geometry proved the plan optimal and the solver was not needed."""
    chosen_by: str = "user"
    """``user`` for a solver named with --solver, ``auto`` for the rule's choice."""
    build_ms: float = 0.0
    solve_ms: float = 0.0
    tasks: list[tuple[int, str]] = field(default_factory=list)
    verified: bool = False
    bound: float | None = None
    optimality: str | None = None
    values: dict[str, float] = field(default_factory=dict)
    """Each criterion of the objective sequence and its value."""
    refinement: dict[str, float] | None = None
    """Euclidean objective: the relative gap reached and the number of rounds."""
    robots: dict[str, list[Waypoint]] | None = None
    """With several robots, each robot's waypoints by its id, in the world's order; None with one."""
    success: dict[str, Any] | None = None
    """The chance of success, its parts and the contingencies (worlds with doors or a deadline only)."""

    @property
    def horizon(self) -> int:
        return len(self.waypoints) - 1

    def to_json(self, timing: bool = True) -> dict[str, Any]:
        solver: dict[str, Any] = {"chosen_by": self.chosen_by, "name": self.solver, "used": self.solver_used}
        if timing:
            solver["build_ms"] = round(self.build_ms, 1)
            solver["solve_ms"] = round(self.solve_ms, 1)
        return {
            "status": self.status,
            "objective": {
                "kind": self.objective_kind,
                "value": round(self.objective_value, 6)
                if self.objective_kind.startswith(Objective.SUCCESS)
                else rounded(self.objective_value),
                "values": {kind: round(v, 6) if kind == Objective.SUCCESS else rounded(v) for kind, v in self.values.items()},
                "bound": None if self.bound is None else rounded(self.bound),
                **(
                    {}
                    if self.refinement is None
                    else {"gap": round(self.refinement["gap"], 6), "rounds": int(self.refinement["rounds"])}
                ),
            },
            "optimality": self.optimality,
            "horizon": self.horizon,
            "solver": solver,
            "verified": self.verified,
            **(
                {"waypoints": [w.to_json() for w in self.waypoints]}
                if self.robots is None
                else {"robots": [{"id": r, "waypoints": [w.to_json() for w in ws]} for r, ws in self.robots.items()]}
            ),
            "tasks": [{"task": t, "k": k} for k, t in self.tasks],
            **({} if self.success is None else {"success": self.success}),
        }


def robots_of(plan_json: dict[str, Any]) -> list[tuple[str | None, list[dict[str, Any]]]]:
    """The (robot id, waypoints) pairs of a plan's JSON form, in the world's order: one pair with the id
    None for a one-robot plan (``waypoints``), one per robot for several (``robots``)."""
    if "robots" in plan_json:
        return [(r["id"], r["waypoints"]) for r in plan_json["robots"]]
    return [(None, plan_json["waypoints"])]


def dumps(data: dict[str, Any]) -> str:
    """The one JSON spelling the tool prints: sorted keys, two-space indent, final newline."""
    return json.dumps(data, sort_keys=True, indent=2, ensure_ascii=False) + "\n"
