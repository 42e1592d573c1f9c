"""Lower bounds and first plans for a mission from exact shortest paths.

A task chain ``T1 U T2 U ... U Tn`` (at the top level, under ``F``, or as a
conjunct) makes the robot complete, in this order, tasks whose poses are often
known in advance. The cheapest way to visit those poses — over every allowed
approach heading, along exact shortest paths — is then a lower bound on the
length of every plan of every horizon; a horizon whose optimum meets it is
globally optimal. Objects move only by the pick-ups the mission asks for, so a
chain that accounts for all of an object's pick-ups knows where each one finds it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..spec import ast
from ..spec.handling import pickup_limits
from ..world import World
from .geometry import Pt, chain_cost, manhattan_distance_to_box

BOUND_DECIMALS = 3
"""Decimals a Euclidean (irrational) length keeps as a bound, rounded down: it stays a bound."""


@dataclass(frozen=True)
class Stage:
    """A task of a forced chain and the poses (heading or None for any, point) that complete it."""

    task: ast.Task
    poses: tuple[tuple[float | None, Pt], ...]

    @property
    def points(self) -> list[Pt]:
        return [p for _, p in self.poses]


def chain_stages(f: ast.Formula, world: World, later_pickups: bool = False) -> list[Stage]:
    """The tasks with known poses of the task chain the formula forces, in order.

    A pick-up of j after the chain's first task is placed where the chain last left j (_left_at) when the
    mission lets no other pick-up move j (docs/semantics.md, "Objects move when the mission asks"): j is not
    ``movable`` and the chain's ``PickUp[j]`` tasks are as many as j's pick-up limit (spec/handling.py), so
    every pick-up of j in every plan is one of the chain's, and j lies where the chain's own drop-offs put
    it. With a limit above the chain's count (another ``PickUp[j]`` or more ``DropOff[j]`` atoms elsewhere
    in the formula) or a movable j, some other pick-up may have moved j before: the task is skipped, and
    the bound keeps its other stages. With ``later_pickups`` every later pick-up is placed so: right for a
    first plan, which the checker then judges.

    The chain's first task, a pick-up of j, is always placed at j's start position: whatever moved j before
    began with a pick-up there, so the robot went there first (the triangle inequality of shortest paths).
    """
    return _stages(f, world, pickup_limits(f), later_pickups)


def _stages(f: ast.Formula, world: World, limits: dict[int | str, int], later_pickups: bool) -> list[Stage]:
    match f:
        case ast.And(a, b):
            return max(_stages(a, world, limits, later_pickups), _stages(b, world, limits, later_pickups), key=len)
        case ast.Eventually(arg, None):
            return _placed(_chain_tasks(arg, bare_task=True), world, limits, later_pickups)
    return _placed(_chain_tasks(f, bare_task=False), world, limits, later_pickups)  # a bare task at the top level can never hold


def _chain_tasks(node: ast.Formula, bare_task: bool) -> list[ast.Task]:
    """The tasks of the chain ``T1 U T2 U ... U Tn`` that starts at ``node``, in order (none when it is not one)."""
    tasks: list[ast.Task] = []
    while isinstance(node, ast.Until) and isinstance(node.left, ast.Task):
        tasks.append(node.left)
        node = node.right
    if isinstance(node, ast.Task) and (tasks or bare_task):
        tasks.append(node)
    return tasks


def _placed(tasks: list[ast.Task], world: World, limits: dict[int | str, int], later_pickups: bool) -> list[Stage]:
    """The chain's tasks whose poses are known, with those poses; the rest are skipped and keep their order."""
    stages = []
    for n, task in enumerate(tasks):
        poses = _task_poses(task, world, tasks[:n], later_pickups or _settled(task, tasks, world, limits))
        if poses is not None:
            stages.append(Stage(task, poses))
    return stages


def _settled(task: ast.Task, chain: list[ast.Task], world: World, limits: dict[int | str, int]) -> bool:
    """Whether every pick-up of ``task``'s object in every plan is one of the chain's (chain_stages)."""
    if not isinstance(task, ast.PickUp) or world.object(task.obj).movable:
        return False
    return sum(isinstance(t, ast.PickUp) and t.obj == task.obj for t in chain) >= limits.get(task.obj, 0)


def _task_poses(
    task: ast.Task, world: World, earlier: list[ast.Task], later_pickup: bool
) -> tuple[tuple[float | None, Pt], ...] | None:
    """Where the robot is when ``task`` completes, or None when that is not fixed in advance; ``later_pickup``
    says whether a pick-up after the chain's first task may be placed (chain_stages)."""
    match task:
        case ast.GoTo(target):
            return ((None, world.point(ast.place(target))),)
        case ast.GoHome():
            return ((None, world.robot.home_point),)
        case ast.DropOff(obj, target) if target is not None:
            return tuple(world.poses_in_front(obj, world.point(ast.place(target))))
        case ast.PickUp(obj) if not earlier or later_pickup:
            where = _left_at(obj, earlier, world)
            return None if where is None else tuple(world.poses_in_front(obj, where))
    return None


def _left_at(obj: int | str, earlier: list[ast.Task], world: World) -> Pt | None:
    """Where the chain's earlier tasks leave the object: the target of its last drop-off, its start position
    when the chain has handled it not at all, None when that drop-off names no target or the chain picked it
    up without a drop-off since."""
    for task in reversed(earlier):
        match task:
            case ast.DropOff(o, target) if o == obj:
                return None if target is None else world.point(ast.place(target))
            case ast.PickUp(o) if o == obj:
                return None
    return world.object(obj).position


def manhattan_lower_bound(mission: ast.Mission, world: World) -> float | None:
    """The exact cost of the forced chain of poses, or None when the mission forces none."""
    return stages_cost(chain_stages(mission.formula, world), world)


def stages_cost(stages: list[Stage], world: World) -> float | None:
    """The least Manhattan length of visiting the stages in order, exact among the obstacles: the Hanan
    grid among rectangles, the L1 visibility graph once there are polygons (geometry._metric says why it
    is exact); None when a stage cannot be reached."""
    if not stages:
        return None
    obstacles = [r for _, r in world.inflated_obstacles()] + [p for _, p in world.inflated_polygons()]
    cost = chain_cost(world.robot.start, [s.points for s in stages], world.workspace, obstacles, metric="manhattan")
    if cost is None or cost.is_integer():
        return cost
    # slanted edges give lengths a grid cannot hold: rounded down to BOUND_DECIMALS, still a bound (CP-SAT's cut)
    return math.floor(cost * 10**BOUND_DECIMALS) / 10**BOUND_DECIMALS


Box = tuple[float, float, float, float]
"""x_lo, x_hi, y_lo, y_hi; infinite sides for a half-plane such as ``x >= 8000``."""


def reach_bound(formula: ast.Formula, world: World) -> float:
    """A lower bound on the Manhattan length of every plan, from the places the formula makes the
    robot reach: ``F in(b)`` costs at least the distance from the start to ``b``, ``F (in(a) & F in(b))``
    the distance to ``a`` plus the gap from ``a`` to ``b``; ``&`` takes the larger, ``|`` the smaller.

    From the start to a point or a region the distance is exact among the obstacles; from one place to the
    next (and to a half-plane) it ignores them, so it is a bound, weaker than the exact chain costs above.
    Places are exact as the encoder enforces them (a point, a region, a half-plane of one coordinate).
    """
    x, y = world.robot.start
    return _lower(formula, (x, x, y, y), world)


def _lower(f: ast.Formula, origin: Box, world: World) -> float:
    """Length the robot, somewhere in ``origin`` now, must still drive for ``f`` to hold now."""
    place = _place(f, world)
    if place is not None:
        return _distance(origin, place, world)
    match f:
        case ast.And(left, right):
            best = max(_lower(left, origin, world), _lower(right, origin, world))
            for here, rest in ((left, right), (right, left)):
                pinned = _place(here, world)
                if pinned is not None:  # the robot is in ``pinned`` now: the rest is driven from there
                    best = max(best, _distance(origin, pinned, world) + _lower(rest, pinned, world))
            return best
        case ast.Or(left, right):
            return min(_lower(left, origin, world), _lower(right, origin, world))
        case ast.Eventually(arg, _) | ast.Next(arg):
            return _lower(arg, origin, world)
        case ast.Always(arg, bound) if bound is None or bound.lo == 0:
            return _lower(arg, origin, world)  # it holds now, among other instants
        case ast.Until(left, right, _) if isinstance(left, ast.Task):  # the task chain: left, then right later
            pinned = _place(left, world)
            if pinned is None:
                return _lower(right, origin, world)
            return _distance(origin, pinned, world) + _lower(right, pinned, world)
        case ast.Until(_, right, _):
            return _lower(right, origin, world)
    return 0.0


def _place(f: ast.Formula, world: World) -> Box | None:
    """Where the reference point is at an instant where ``f`` holds, when ``f`` pins it."""
    match f:
        case ast.In(region):
            r = world.regions[region]
            return (r.x.lo, r.x.hi, r.y.lo, r.y.hi)
        case ast.At(target) | ast.GoTo(target):
            px, py = world.point(ast.place(target))
            return (px, px, py, py)
        case ast.Home() | ast.GoHome():
            px, py = world.robot.home_point
            return (px, px, py, py)
        case ast.DropOff(obj, target) if target is not None:
            poses = [p for _, p in world.poses_in_front(obj, world.point(ast.place(target)))]
            return (min(p[0] for p in poses), max(p[0] for p in poses), min(p[1] for p in poses), max(p[1] for p in poses))
        case ast.Relation():
            return _half_plane(f)
    return None


def _half_plane(f: ast.Relation) -> Box | None:
    """``a·x + c ⋈ 0`` (or y) as a box with infinite sides; None for any other relation."""
    if f.op not in ("<=", "<", ">=", ">", "="):
        return None
    coefs: dict[ast.Shifted, float] = {}
    for side, sign in ((f.lhs, 1.0), (f.rhs, -1.0)):
        for term, a in side.coefs:
            coefs[term] = coefs.get(term, 0.0) + sign * a
    coefs = {t: a for t, a in coefs.items() if a != 0.0}
    if len(coefs) != 1:
        return None
    ((term, a),) = coefs.items()
    if term.shifts or term.var.obj is not None or term.var.name not in ("x", "y"):
        return None
    value = -(f.lhs.const - f.rhs.const) / a
    below = f.op in ("<=", "<") if a > 0 else f.op in (">=", ">")
    lo, hi = (-math.inf, value) if below else (value, math.inf)
    if f.op == "=":
        lo = hi = value
    return (lo, hi, -math.inf, math.inf) if term.var.name == "x" else (-math.inf, math.inf, lo, hi)


def _distance(origin: Box, place: Box, world: World) -> float:
    """Between a point and a bounded region (either way round: the distance is symmetric), the exact
    distance among the obstacles; between two points (the task chain's exact legs measure those), two
    regions, or to a half-plane, the distance ignoring them."""
    gap = _gap(origin, place)
    points = [b[0] == b[1] and b[2] == b[3] for b in (origin, place)]
    if not all(map(math.isfinite, origin + place)) or all(points) or not any(points):
        return gap
    (point, box) = ((origin[0], origin[2]), place) if points[0] else ((place[0], place[2]), origin)
    obstacles = [r for _, r in world.inflated_obstacles()]
    exact = manhattan_distance_to_box(point, box, world.workspace, obstacles)
    return gap if exact is None else max(gap, exact)


def _gap(a: Box, b: Box) -> float:
    """The Manhattan distance between two boxes, ignoring obstacles."""
    dx = max(0.0, b[0] - a[1], a[0] - b[1])
    dy = max(0.0, b[2] - a[3], a[2] - b[3])
    return dx + dy
