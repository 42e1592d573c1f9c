"""Lower bounds and first plans for a mission from exact shortest paths.

A task chain ``T1 U T2 U ... U Tn`` (at the top level, under ``F``, or as a
conjunct) makes the robot complete, in this order, tasks whose poses are often
known in advance. The cheapest way to visit those poses — over every allowed
approach heading, along exact shortest paths — is then a lower bound on the
length of every plan of every horizon; a horizon whose optimum meets it is
globally optimal.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..spec import ast
from ..world import World
from .geometry import Pt, chain_cost


@dataclass(frozen=True)
class Stage:
    """A task of a forced chain and the poses (heading or None for any, point) that complete it."""

    task: ast.Task
    poses: tuple[tuple[float | None, Pt], ...]

    @property
    def points(self) -> list[Pt]:
        return [p for _, p in self.poses]


def _task_poses(
    task: ast.Task, world: World, earlier: list[Stage], first: bool, later_pickups: bool
) -> tuple[tuple[float | None, Pt], ...] | None:
    """Where the robot is when ``task`` completes, or None when that is not fixed in advance."""
    match task:
        case ast.GoTo(target):
            return ((None, world.point(ast.place(target))),)
        case ast.GoHome():
            return ((None, world.robot.home_point),)
        case ast.DropOff(obj, target) if target is not None:
            return tuple(world.poses_in_front(obj, world.point(ast.place(target))))
        case ast.PickUp(obj) if first or later_pickups:
            # A later pick-up may find the object moved by an earlier, unasked one: not for bounds.
            dropped = [s.task.target for s in earlier if isinstance(s.task, ast.DropOff) and s.task.obj == obj]
            where = world.point(ast.place(dropped[-1])) if dropped else world.object(obj).position
            return tuple(world.poses_in_front(obj, where))
    return None


def chain_stages(f: ast.Formula, world: World, later_pickups: bool = False) -> list[Stage]:
    """The tasks with known poses of the task chain the formula forces, in order.

    With ``later_pickups``, a pick-up after the first task is placed where the chain last left the
    object: right for a first plan, which the checker then judges, but not a bound.
    """
    match f:
        case ast.And(a, b):
            return max(chain_stages(a, world, later_pickups), chain_stages(b, world, later_pickups), key=len)
        case ast.Eventually(arg, None):
            return _chain(arg, world, True, later_pickups)
    return _chain(f, world, False, later_pickups)  # a bare task at the top level can never hold


def _chain(node: ast.Formula, world: World, bare_task: bool, later_pickups: bool) -> list[Stage]:
    stages: list[Stage] = []
    first = True
    while True:
        if isinstance(node, ast.Until) and isinstance(node.left, ast.Task):
            task, rest = node.left, node.right
        elif isinstance(node, ast.Task) and (stages or bare_task):
            task, rest = node, None
        else:
            return stages
        poses = _task_poses(task, world, stages, first, later_pickups)
        first = False
        if poses is not None:  # a task whose pose is not known is skipped: the rest keep their order
            stages.append(Stage(task, poses))
        if rest is None:
            return stages
        node = rest


def manhattan_lower_bound(mission: ast.Mission, world: World) -> float | None:
    """The exact cost of the forced chain of poses, or None when the mission forces none."""
    return stages_cost(chain_stages(mission.formula, world), world)


def stages_cost(stages: list[Stage], world: World) -> float | None:
    if not stages:
        return None
    obstacles = [r for _, r in world.inflated_obstacles()]
    return chain_cost(world.robot.start, [s.points for s in stages], world.workspace, obstacles, metric="manhattan")
