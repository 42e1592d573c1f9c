"""Unordered tasks: the best order is a small travelling-salesman problem over exact leg lengths.

A mission ``F T1 & F T2 & ... & F Tn`` (with any other conjuncts beside) leaves the order of its
tasks free. When every task's poses are known, every plan visits those poses at some instants, in
some order; between two consecutive visits it travels at least the exact shortest distance. So the
least total over every order (and every choice of pose) is a lower bound on the Manhattan length of
every plan of every horizon, and the cheapest order is a first plan to try.

Which missions: the conjuncts ``F T`` without bounds, where T is ``GoTo``, ``GoHome``,
``DropOff[j, target]`` or ``PickUp[j]``, each object at most once in a drop-off; a drop-off of j
needs j picked up before it, and the first pick-up of j happens where j lies at the start (objects
move only when carried), so every drop-off brings a pick-up visit of its object ordered before it
(``F PickUp[j]`` is that same visit). Nothing else of the mission is used, so the bound holds for it.

The bound allows any order consistent with those precedences (a plan may set an object down on the
way and fetch it later); the first plan keeps to orders a one-object robot can follow (each pick-up
followed by the drop-off of that object), and the checker judges it against the whole mission.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..spec import ast
from ..world import World
from .geometry import Pt, distance_table, free

MAX_VISITS = 12
"""Held–Karp is O(2^n n² c²) for n visits of c poses each: 12 visits stay well under a second."""


@dataclass(frozen=True)
class Visit:
    """A task the plan must complete, where it can complete it, and which visit must come first."""

    task: ast.Task
    poses: tuple[tuple[float | None, Pt], ...]
    after: int | None = None
    """Index of the visit that precedes this one (a drop-off's pick-up)."""
    carries: int | None = None
    """For a pick-up: the object it takes, so that a one-object order can be told apart."""


@dataclass(frozen=True)
class Tour:
    cost: float
    order: tuple[int, ...]
    """Indices of the visits in the order travelled."""


def unordered_visits(formula: ast.Formula, world: World) -> list[Visit] | None:
    """The visits of a conjunction of eventual tasks, or None when the mission is not of that kind
    (fewer than two such tasks, a task whose pose is not known, an object dropped twice)."""
    tasks = [
        c.arg for c in ast.conjuncts(formula) if isinstance(c, ast.Eventually) and c.bound is None and isinstance(c.arg, ast.Task)
    ]
    if len(tasks) < 2:
        return None
    visits: list[Visit] = []
    pickup_of: dict[int, int] = {}
    dropped: set[int] = set()

    def pickup(obj: int) -> int:
        if obj not in pickup_of:
            pickup_of[obj] = len(visits)
            poses = tuple(world.poses_in_front(obj, world.object(obj).position))
            visits.append(Visit(ast.PickUp(obj), poses, carries=obj))
        return pickup_of[obj]

    for task in dict.fromkeys(tasks):  # a task named twice is one visit
        match task:
            case ast.GoTo(target):
                visits.append(Visit(task, ((None, world.point(ast.place(target))),)))
            case ast.GoHome():
                visits.append(Visit(task, ((None, world.robot.home_point),)))
            case ast.PickUp(obj):
                pickup(obj)
            case ast.DropOff(obj, target) if target is not None and obj not in dropped:
                dropped.add(obj)
                before = pickup(obj)
                visits.append(Visit(task, tuple(world.poses_in_front(obj, world.point(ast.place(target)))), after=before))
            case _:
                return None
    if len(visits) < 2 or len(visits) > MAX_VISITS:
        return None
    return visits


def best_tour(visits: list[Visit], world: World, one_object: bool) -> Tour | None:
    """The cheapest order of the visits from the robot's start (Held–Karp over subsets and pose choices),
    keeping to one carried object at a time when ``one_object``; None when no order reaches them all."""
    obstacles = [r for _, r in world.inflated_obstacles()]
    start = (float(world.robot.start[0]), float(world.robot.start[1]))
    poses = [[(float(p[0]), float(p[1])) for _, p in v.poses if free(p, world.workspace, obstacles)] for v in visits]
    points = list(dict.fromkeys([start, *(p for ps in poses for p in ps)]))
    if not free(start, world.workspace, obstacles):
        return None
    table = distance_table(points, world.workspace, obstacles)
    n = len(visits)
    drop_of = {v.after: i for i, v in enumerate(visits) if v.after is not None}
    # layers[mask][(i, p)]: the least cost (and its order) of visiting the set ``mask``, ending at visit i in pose p
    layers: dict[int, dict[tuple[int, Pt], tuple[float, tuple[int, ...]]]] = {}
    for i, v in enumerate(visits):
        if v.after is None:
            for p in poses[i]:
                if p in table[start]:
                    _keep(layers.setdefault(1 << i, {}), (i, p), table[start][p], (i,))
    for mask in range(1, 1 << n):  # a transition only adds a visit, so every mask comes after its subsets
        for (_, p), (cost, order) in layers.get(mask, {}).items():
            carrying = _carrying(visits, mask, drop_of)
            for j, v in enumerate(visits):
                if mask >> j & 1 or (v.after is not None and not mask >> v.after & 1):
                    continue
                if one_object and v.carries is not None and carrying:
                    continue
                for q in poses[j]:
                    if q in table[p]:
                        _keep(layers.setdefault(mask | 1 << j, {}), (j, q), cost + table[p][q], order + (j,))
    full = layers.get((1 << n) - 1)
    if not full:
        return None
    cost, order = min(full.values())
    return Tour(cost, order)


def _carrying(visits: list[Visit], mask: int, drop_of: dict[int, int]) -> bool:
    """Whether, after the visits of ``mask``, some object is picked up and not yet set down."""
    return any(
        mask >> i & 1 and v.carries is not None and (i not in drop_of or not mask >> drop_of[i] & 1) for i, v in enumerate(visits)
    )


def _keep(layer: dict, key: tuple, cost: float, order: tuple[int, ...]) -> None:
    """Keep the cheaper of two ways to a state; on a tie the lexicographically first order (determinism)."""
    old = layer.get(key)
    if old is None or (cost, order) < old:
        layer[key] = (cost, order)


def ordered_chain(visits: list[Visit], tour: Tour) -> ast.Formula:
    """The tour as a task chain ``T1 U T2 U ... U Tn``: the form a first plan is built from."""
    tasks = [visits[i].task for i in tour.order]
    chain: ast.Formula = tasks[-1]
    for task in reversed(tasks[:-1]):
        chain = ast.Until(task, chain, None)
    return chain
