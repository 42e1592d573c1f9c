"""Exact geometry for several robots: missions of go-to tasks as an assignment over exact leg lengths.

For a mission that is a conjunction of ``F GoTo(p)`` (each unqualified, any robot may do it, or
``@r``), every plan visits every place, and the first visit of each place comes after either the start of
the robot that makes it or that robot's visit of another of the places. Each start and each place
precedes at most one such first visit, so the plan's Manhattan length is at least the cheapest assignment
of a predecessor to every place (a start, used once, or another place, used once), each arc costed by the
exact shortest path among the obstacles (an arc between places by the robot with the shortest one). Keeping
the robots apart only adds constraints, so the bound holds for every plan of every horizon. Solved with
``scipy.optimize.linear_sum_assignment``.

The first plan sends robot after robot along its exact shortest legs to the places of the cheapest
assignment with one place per robot, the others staying; it is used only if the independent checker
accepts it (robots may meet on the way).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from ..check.verify import verify_plan
from ..plan import Objective, Primitive, Waypoint
from ..spec import ast
from ..world import Robot, World
from .firstplan import geometric_plan
from .geometry import Pt, manhattan_shortest_path

UNREACHABLE = 1e15
"""The cost of an arc no robot can take (no path, or a place reserved for another robot)."""


@dataclass(frozen=True)
class Allocation:
    bound: float
    """A lower bound on the Manhattan length of every plan of the mission."""
    first: dict[str, list[Waypoint]] | None
    """A checked plan: each robot's waypoints by id; None when the one-place-per-robot plan fails the check."""


def _conjuncts(f: ast.Formula) -> list[ast.Formula]:
    return _conjuncts(f.left) + _conjuncts(f.right) if isinstance(f, ast.And) else [f]


def goto_places(formula: ast.Formula, world: World) -> list[tuple[str | None, Pt]] | None:
    """(robot or None, point) of each ``F GoTo(p)`` conjunct, when the formula has nothing else."""
    found = []
    for part in _conjuncts(formula):
        if not (isinstance(part, ast.Eventually) and part.bound is None and isinstance(part.arg, ast.GoTo)):
            return None
        goto = part.arg
        robot = None if goto.robot is None else world.robot_named(goto.robot)
        found.append((goto.robot, world.point(ast.place(goto.target), robot)))
    return found or None


def _leg(world: World, robot: Robot, a: Pt, b: Pt) -> float:
    obstacles = [r for _, r in world.inflated_obstacles(robot)]
    path = manhattan_shortest_path(a, b, world.workspace, obstacles)
    return UNREACHABLE if path is None else path.length


def allocation(mission: ast.Mission, world: World) -> Allocation | None:
    """The assignment bound and a checked first plan for a go-to mission of several robots, else None."""
    places = goto_places(mission.formula, world)
    if places is None:
        return None
    from scipy.optimize import linear_sum_assignment  # only for such missions

    robots = world.robots
    eligible = [[r for r in robots if who is None or r.name == who] for who, _ in places]
    start_arcs = [
        [_leg(world, r, r.start, p) if r in eligible[i] else UNREACHABLE for r in robots] for i, (_, p) in enumerate(places)
    ]
    place_arcs = [
        [UNREACHABLE if i == j else min(_leg(world, r, q, p) for r in eligible[i]) for j, (_, q) in enumerate(places)]
        for i, (_, p) in enumerate(places)
    ]
    cost = [start_arcs[i] + place_arcs[i] for i in range(len(places))]
    rows, cols = linear_sum_assignment(cost)
    chosen = [cost[i][j] for i, j in zip(rows, cols)]
    if max(chosen) >= UNREACHABLE:
        return None
    bound = float(sum(chosen))
    return Allocation(bound, _first_plan(mission, world, places, start_arcs) if len(places) <= len(robots) else None)


def _first_plan(
    mission: ast.Mission, world: World, places: list[tuple[str | None, Pt]], start_arcs: list[list[float]]
) -> dict[str, list[Waypoint]] | None:
    """One place per robot by the cheapest assignment, each robot along its own fewest-step shortest legs,
    padded with Stay steps to a common horizon; None unless the checker accepts it."""
    from scipy.optimize import linear_sum_assignment

    rows, cols = linear_sum_assignment(start_arcs)
    if any(start_arcs[i][j] >= UNREACHABLE for i, j in zip(rows, cols)):
        return None
    traces: dict[str, list[Waypoint]] = {}
    for i, j in zip(rows, cols):
        robot = world.robots[j]
        alone = world.model_copy(update={"robot": robot, "fleet": ()})
        found = geometric_plan(ast.Mission(ast.Eventually(ast.GoTo(ast.Point(*places[i][1])))), alone)
        if found is None:
            return None
        traces[robot.name] = found[0]
    for robot in world.robots:
        if robot.name not in traces:
            traces[robot.name] = [
                Waypoint(0, Primitive.START, *robot.start, robot.heading, None, {o.id: o.position for o in world.objects})
            ]
    horizon = max(len(ws) for ws in traces.values()) - 1
    padded = {r.name: _padded(traces[r.name], horizon) for r in world.robots}
    plan = {
        "objective": {"kind": Objective.MANHATTAN, "value": sum(_length(ws) for ws in padded.values())},
        "robots": [{"id": name, "waypoints": [w.to_json() for w in ws]} for name, ws in padded.items()],
    }
    return None if verify_plan(mission.formula, world, plan) else padded


def _length(waypoints: list[Waypoint]) -> float:
    return sum(abs(b.x - a.x) + abs(b.y - a.y) for a, b in zip(waypoints, waypoints[1:]))


def _padded(waypoints: list[Waypoint], horizon: int) -> list[Waypoint]:
    last = waypoints[-1]
    return waypoints + [
        replace(last, k=k, primitive=Primitive.STAY, object=None, target=None) for k in range(len(waypoints), horizon + 1)
    ]
