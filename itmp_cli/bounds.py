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

from .geometry import Pt, chain_cost
from .spec import ast
from .world import World


@dataclass(frozen=True)
class Stage:
    """A task of a forced chain and the poses (heading or None for any, point) that complete it."""

    task: ast.Task
    poses: tuple[tuple[float | None, Pt], ...]

    @property
    def points(self) -> list[Pt]:
        return [p for _, p in self.poses]


def _task_poses(task: ast.Task, world: World, first: bool) -> tuple[tuple[float | None, Pt], ...] | None:
    """Where the robot is when ``task`` completes, or None when that is not fixed in advance."""
    match task:
        case ast.GoTo(target):
            return ((None, world.point(ast.place(target))),)
        case ast.GoHome():
            return ((None, world.robot.home_point),)
        case ast.DropOff(obj, target) if target is not None:
            return tuple(world.poses_in_front(obj, world.point(ast.place(target))))
        case ast.PickUp(obj) if first:
            # Only the first task: a later pick-up may find the object moved by an earlier, unasked one.
            return tuple(world.poses_in_front(obj, world.object(obj).position))
    return None


def chain_stages(f: ast.Formula, world: World) -> list[Stage]:
    """The longest prefix of a task chain the formula forces, in order."""
    match f:
        case ast.And(a, b):
            return max(chain_stages(a, world), chain_stages(b, world), key=len)
        case ast.Eventually(arg, None):
            return _chain(arg, world, bare_task=True)
    return _chain(f, world, bare_task=False)  # a bare task at the top level can never hold


def _chain(node: ast.Formula, world: World, bare_task: bool) -> list[Stage]:
    stages: list[Stage] = []
    while True:
        if isinstance(node, ast.Until) and isinstance(node.left, ast.Task):
            task, rest = node.left, node.right
        elif isinstance(node, ast.Task) and (stages or bare_task):
            task, rest = node, None
        else:
            return stages
        poses = _task_poses(task, world, first=not stages)
        if poses is None:
            return stages
        stages.append(Stage(task, poses))
        if rest is None:
            return stages
        node = rest


def manhattan_lower_bound(mission: ast.Mission, world: World) -> float | None:
    """The exact cost of the forced chain of poses, or None when the mission forces none."""
    stages = chain_stages(mission.formula, world)
    if not stages:
        return None
    obstacles = [r for _, r in world.inflated_obstacles()]
    return chain_cost(world.robot.start, [s.points for s in stages], world.workspace, obstacles, metric="manhattan")
