"""The plan as the checker reads it (docs/output.md), with its own JSON reader: each robot's waypoints as
states, what a waypoint leaves out filled in from the primitives and the world, and τ, within which the
trace's numbers compare. Nothing here is shared with the encoder."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..plan import HANDLING, Objective, Primitive
from ..spec.format import format_number
from ..world import Pt, Robot, World, normalise_heading, pose_offset

TOLERANCE = 0.01
"""τ of docs/semantics.md: how far the checker lets a printed number be from the one the rules give."""
PRIMITIVES = tuple(Primitive)
OBJECTIVE_KINDS = tuple(Objective)
WAYPOINT_KEYS = ("k", "primitive", "theta", "x", "y")
"""What every waypoint must give; ``object`` too for PickUp and DropOff. The rest (``carrying``, ``objects``,
``target``) follows from the primitives and the world, and is checked where it is given (docs/output.md)."""


@dataclass(frozen=True, order=True)
class Violation:
    """One reason a plan is rejected; ordering by instant makes reports read along the trace."""

    k: int  # instant, or the instant a step ends at; -1 for whole-plan problems
    kind: str  # workspace, collision, primitive, object, pickup, spec, objective, format
    message: str

    def __str__(self) -> str:
        return f"{'plan' if self.k < 0 else f'k={self.k}'}: {self.message}"


class PlanFormatError(ValueError):
    """The plan dict does not have the shape of docs/output.md, so nothing else can be checked."""

    def __init__(self, k: int, message: str):
        super().__init__(message)
        self.k = k


@dataclass(frozen=True)
class State:
    """One waypoint: the state at instant k and the primitive of the step that ended there."""

    k: int
    primitive: str
    object: int | None
    target: Pt | None
    x: float
    y: float
    theta: float
    carrying: int | None
    objects: dict[int, Pt]

    @property
    def position(self) -> Pt:
        return (self.x, self.y)


@dataclass(frozen=True)
class Trace:
    robots: dict[str, tuple[State, ...]]
    """Each robot's states by its id, in the world's order; one entry in a one-robot world."""
    objective_kind: str | None
    """None for a plain trace without ``objective``: nothing reported, nothing to compare."""
    objective_values: dict[str, float]
    """Each criterion of a lexicographic objective (``kind`` a comma-separated sequence) and its value."""
    claims: dict[str, Any]
    """What the plan says about itself beyond its waypoints (horizon, bound, optimality), to hold against them."""

    @property
    def states(self) -> tuple[State, ...]:
        """The first robot's states (the only robot's, in a one-robot world)."""
        return next(iter(self.robots.values()))

    @property
    def horizon(self) -> int:
        return len(self.states) - 1


# --------------------------------------------------------------------------- reading the plan


LARGEST = 1e15
"""Largest magnitude of a number of a plan: far beyond what a world holds (docs/semantics.md, "Tolerance"),
and small enough that the sums the checker makes of a plan's numbers stay finite."""


def _number(value: Any, k: int, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or abs(value) > LARGEST:
        raise PlanFormatError(k, f"{what} must be a finite number within ±{LARGEST:g}, got {value!r}")
    return float(value)


def _optional_id(value: Any, k: int, what: str) -> int | None:
    if value is not None and (isinstance(value, bool) or not isinstance(value, int)):
        raise PlanFormatError(k, f"{what} must be an object id or null, got {value!r}")
    return value


def _pair(value: Any, k: int, what: str) -> Pt:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise PlanFormatError(k, f"{what} must be [x, y], got {value!r}")
    return (_number(value[0], k, what), _number(value[1], k, what))


def _read_waypoint(raw: Any, k: int, before: State | None, world: World, robot: Robot) -> State:
    """Waypoint k as given; what it leaves out is what follows from the one before and its primitive."""
    if not isinstance(raw, dict):
        raise PlanFormatError(k, f"waypoint {k} is not a JSON object")
    missing = [key for key in WAYPOINT_KEYS if key not in raw]
    if missing:
        raise PlanFormatError(k, f"waypoint {k} lacks {', '.join(missing)}")
    if isinstance(raw["k"], bool) or not isinstance(raw["k"], int) or raw["k"] != k:
        raise PlanFormatError(k, f"waypoints must be numbered 0..K in order: position {k} holds k={raw['k']!r}")
    primitive = raw["primitive"]
    if primitive not in PRIMITIVES:
        raise PlanFormatError(k, f"waypoint {k}: unknown primitive {primitive!r} (one of {', '.join(PRIMITIVES)})")
    if (k == 0) != (primitive == Primitive.START):
        raise PlanFormatError(k, f"waypoint {k}: 'Start' is the primitive of waypoint 0 and of no other")
    obj = _optional_id(raw.get("object"), k, f"waypoint {k}: object")
    if (obj is None) == (primitive in HANDLING):
        raise PlanFormatError(k, f"waypoint {k}: {primitive} {'needs' if obj is None else 'takes no'} object id")
    x, y = _number(raw["x"], k, f"waypoint {k}: x"), _number(raw["y"], k, f"waypoint {k}: y")
    theta = _number(raw["theta"], k, f"waypoint {k}: theta")
    if "carrying" in raw:
        carrying = _optional_id(raw["carrying"], k, f"waypoint {k}: carrying")
    else:
        carrying = _carried_after(before, primitive, obj)
    if "objects" in raw:
        objects = raw["objects"]
        if not isinstance(objects, dict) or not all(
            isinstance(i, str) and i.isascii() and i.isdigit() and len(i) <= 18 and str(int(i)) == i for i in objects
        ):
            raise PlanFormatError(k, f"waypoint {k}: objects must map object ids (digits, no leading zero) to [x, y]")
        positions = {int(i): _pair(p, k, f"waypoint {k}: object {i}") for i, p in objects.items()}
    elif len(world.robots) > 1 and world.objects:
        # One robot's waypoints cannot tell where another robot left an object: say where they all are.
        raise PlanFormatError(
            k, f"waypoint {k}: with several robots and objects, each waypoint gives 'objects' (where every object is)"
        )
    else:
        positions = {
            o.id: front_of(x, y, theta, world, o.id, robot)
            if carrying == o.id
            else (o.position if before is None else before.objects.get(o.id, o.position))
            for o in world.objects
        }
    target = raw.get("target")
    return State(
        k=k,
        primitive=primitive,
        object=obj,
        target=None if target is None else _pair(target, k, f"waypoint {k}: target"),
        x=x,
        y=y,
        theta=theta,
        carrying=carrying,
        objects=positions,
    )


def _carried_after(before: State | None, primitive: str, obj: int | None) -> int | None:
    """What the robot holds after a step, by the primitives' effects alone (the robot starts empty-handed)."""
    if before is None or primitive == Primitive.DROPOFF:
        return None
    return obj if primitive == Primitive.PICKUP else before.carrying


def _read_states(waypoints: Any, world: World, robot: Robot) -> tuple[State, ...]:
    if not isinstance(waypoints, list) or not waypoints:
        raise PlanFormatError(-1, "waypoints must be a list of the states at instants 0..K")
    states: list[State] = []
    for k, raw in enumerate(waypoints):
        states.append(_read_waypoint(raw, k, states[-1] if states else None, world, robot))
    return tuple(states)


def _read_fleet(plan: dict, world: World) -> dict[str, tuple[State, ...]]:
    """Each robot's states: ``waypoints`` in a one-robot world, ``robots: [{id, waypoints}]`` with several."""
    if len(world.robots) == 1:
        if "waypoints" not in plan:
            raise PlanFormatError(-1, "the plan lacks waypoints")
        return {world.robots[0].name: _read_states(plan["waypoints"], world, world.robots[0])}
    entries = plan.get("robots")
    ids = [r.name for r in world.robots]
    if not isinstance(entries, list) or not all(isinstance(e, dict) and "waypoints" in e for e in entries):
        raise PlanFormatError(-1, f"a plan of robots {', '.join(ids)} lists robots: [{{id, waypoints}}, ...]")
    if [e.get("id") for e in entries] != ids:
        listed = ", ".join(str(e.get("id")) for e in entries)
        raise PlanFormatError(-1, f"the plan's robots are {listed}; the world's are {', '.join(ids)}, in this order")
    fleet = {e["id"]: _read_states(e["waypoints"], world, world.robot_named(e["id"])) for e in entries}
    if len({len(states) for states in fleet.values()}) > 1:
        raise PlanFormatError(-1, "every robot's waypoints must cover the same instants 0..K")
    return fleet


def read_trace(plan: Any, world: World) -> Trace:
    if not isinstance(plan, dict):
        raise PlanFormatError(-1, "the plan is not a JSON object")
    fleet = _read_fleet(plan, world)
    horizon = plan.get("horizon")
    if horizon is not None and (isinstance(horizon, bool) or not isinstance(horizon, int) or horizon < 0):
        raise PlanFormatError(-1, f"horizon must be a non-negative integer, got {horizon!r}")
    kind, values = _read_objective(plan.get("objective"))
    claims = {key: plan[key] for key in ("horizon", "optimality", "status") if plan.get(key) is not None}
    bound = plan["objective"].get("bound") if kind is not None else None
    if bound is not None:
        claims["bound"] = _number(bound, -1, "objective.bound")
    return Trace(fleet, kind, values, claims)


def _read_objective(objective: Any) -> tuple[str | None, dict[str, float]]:
    """The objective the plan reports, as (kind, value of each criterion), or (None, {}) when it reports none."""
    if objective is None:
        return None, {}
    kinds = str(objective.get("kind", "")).split(",") if isinstance(objective, dict) else []
    if not kinds or any(kind not in OBJECTIVE_KINDS for kind in kinds):
        names = " | ".join(OBJECTIVE_KINDS)
        raise PlanFormatError(
            -1, f"objective must be {{kind: {names} (or a comma-separated sequence), value}}, got {objective!r}"
        )
    value = _number(objective.get("value"), -1, "objective.value")
    raw_values = objective.get("values", {kinds[0]: value})
    if not isinstance(raw_values, dict) or set(raw_values) - set(kinds):
        raise PlanFormatError(-1, f"objective.values must map the criteria of {objective['kind']!r} to numbers")
    values = {kind: _number(v, -1, f"objective.values.{kind}") for kind, v in raw_values.items()}
    values.setdefault(kinds[0], value)
    if values[kinds[0]] != value:
        raise PlanFormatError(
            -1, f"objective.value must be the value of the first criterion, {format_number(values[kinds[0]])} in objective.values"
        )
    return objective["kind"], values


# --------------------------------------------------------------------------- comparisons within τ


def close(a: Pt, b: Pt) -> bool:
    return abs(a[0] - b[0]) <= TOLERANCE and abs(a[1] - b[1]) <= TOLERANCE


def same_heading(a: float, b: float) -> bool:
    gap = abs(normalise_heading(a) - normalise_heading(b))
    return min(gap, 360.0 - gap) <= TOLERANCE


def heading_in(heading: float, allowed: tuple[float, ...]) -> bool:
    return any(same_heading(heading, h) for h in allowed)


def front_of(x: float, y: float, theta: float, world: World, obj: int, robot: Robot) -> Pt:
    """Where the robot at (x, y) facing ``theta`` holds object ``obj``: half its side ahead, plus half the
    object's if it has a size."""
    dx, dy = pose_offset(robot.size + (world.object(obj).size or 0.0), theta)
    return (x + dx, y + dy)
