"""The mission on the trace: a direct recursive evaluator of the formula over the instants 0..K, straight
from the semantics table of docs/semantics.md (nothing shared with the encoder's rows), and why a false
mission fails."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

from ..plan import Primitive
from ..spec import ast
from ..spec.format import format_formula
from ..world import HOME, Pt, World
from .segments import enters_open_box
from .trace import TOLERANCE, State, Trace, Violation, close

_RELATIONS: dict[str, Callable[[float, float], bool]] = {
    # Each takes lhs - rhs and the tolerance; "<=" / ">", ">=" / "<" and "=" / "!=" are exact complements.
    "<=": lambda d, t: d <= t,
    ">": lambda d, t: d > t,
    ">=": lambda d, t: d >= -t,
    "<": lambda d, t: d < -t,
    "=": lambda d, t: abs(d) <= t,
    "!=": lambda d, t: abs(d) > t,
}


def _tolerance(term: ast.LinTerm) -> float:
    """τ scaled by the coefficients, which multiply the rounding of the printed coordinates."""
    return TOLERANCE * max(1.0, sum(abs(c) for _, c in term.coefs))


def _is_chain(node: ast.Formula) -> bool:
    return isinstance(node, ast.Until) and isinstance(node.left, ast.Task)


class Evaluator:
    """Truth of formula nodes at instants, straight from the semantics table, memoised per (node, k); one
    method per kind of node (_MEANINGS)."""

    def __init__(self, trace: Trace, world: World):
        self.robots = trace.robots
        self.last = trace.horizon
        self.world = world
        self.memo: dict[tuple[ast.Formula, int], bool] = {}

    def holds(self, node: ast.Formula, k: int) -> bool:
        key = (node, k)
        if key not in self.memo:
            self.memo[key] = self._compute(node, k)
        return self.memo[key]

    def _point(self, target: ast.Target, robot: str) -> Pt:
        return self.world.point(ast.place(target), self.world.robot_named(robot))

    def _step_is(self, robot: str, k: int, primitive: str, obj: int | None) -> bool:
        s = self.robots[robot][k]
        return k > 0 and s.primitive == primitive and s.object == obj

    def _doers(self, robot: str | None) -> list[str]:
        """Who may do a task: the robot it names, or any robot."""
        return list(self.robots) if robot is None else [robot]

    def _one(self, robot: str | None) -> str:
        """Whom a state atom is about: the robot it names, or the only one (check/verify.py refuses
        unqualified state atoms where there are several)."""
        return robot if robot is not None else next(iter(self.robots))

    def _went(self, robot: str, k: int, target: ast.Target) -> bool:
        return self._step_is(robot, k, Primitive.GOTO, None) and close(self.robots[robot][k].position, self._point(target, robot))

    def _value(self, term: ast.LinTerm, k: int) -> float:
        total = term.const
        for shifted, coef in term.coefs:
            instant = k
            for run in shifted.shifts:  # next/prev from the outermost in; past the ends the trace stutters
                instant = min(max(instant + run, 0), self.last)
            var = shifted.var
            s = self.robots[self._one(var.robot or None)][instant]
            if var.obj is None:
                total += coef * {"x": s.x, "y": s.y, "theta": s.theta}[var.name]
            else:
                total += coef * dict(zip(("obj.x", "obj.y"), s.objects[var.obj]))[var.name]
        return total

    def _window(self, k: int, bound: ast.Bound | None) -> range:
        """Instants [k+a, k+b] ∩ [0, K], or [k, K] without a bound."""
        if bound is None:
            return range(k, self.last + 1)
        return range(max(k + bound.lo, 0), min(k + bound.hi, self.last) + 1)

    def _past_window(self, k: int, bound: ast.Bound | None) -> range:
        """Instants [k-b, k-a] ∩ [0, k], or [0, k] without a bound."""
        if bound is None:
            return range(0, k + 1)
        return range(max(k - bound.hi, 0), k - bound.lo + 1)

    def _after(self, i: int, bound: ast.Bound | None) -> range:
        """Where a task chain's right side may hold once its task held at i."""
        return range(i + 1, self.last + 1) if bound is None else self._window(i, bound)

    def _compute(self, node: ast.Formula, k: int) -> bool:
        meaning = _MEANINGS.get(type(node))
        if meaning is None:
            raise TypeError(f"no meaning for formula node {node!r}")
        return meaning(self, node, k)

    def _state(self, robot: str | None, k: int) -> State:
        """The state at k of the robot a state atom is about."""
        return self.robots[self._one(robot)][k]

    # ----------------------------------------------------------------- atoms

    def _const(self, node: ast.Const, k: int) -> bool:
        return node.value

    def _pick_up(self, node: ast.PickUp, k: int) -> bool:  # by the robot named, or by any robot
        return any(self._step_is(r, k, Primitive.PICKUP, node.obj) for r in self._doers(node.robot))

    def _drop_off(self, node: ast.DropOff, k: int) -> bool:
        dropped = any(self._step_is(r, k, Primitive.DROPOFF, node.obj) for r in self._doers(node.robot))
        if node.target is None:
            return dropped
        return dropped and close(self._state(node.robot, k).objects[node.obj], self._point(node.target, self._one(node.robot)))

    def _go_to(self, node: ast.GoTo, k: int) -> bool:
        return any(self._went(r, k, node.target) for r in self._doers(node.robot))

    def _go_home(self, node: ast.GoHome, k: int) -> bool:  # unqualified: every robot completes its GoTo home at k
        return all(self._went(r, k, HOME) for r in self._doers(node.robot))

    def _carrying(self, node: ast.Carrying, k: int) -> bool:
        return self._state(node.robot, k).carrying == node.obj

    def _at(self, node: ast.At, k: int) -> bool:
        return close(self._state(node.robot, k).position, self._point(node.target, self._one(node.robot)))

    def _home(self, node: ast.Home, k: int) -> bool:
        return close(self._state(node.robot, k).position, self._point(HOME, self._one(node.robot)))

    def _through(self, node: ast.Through, k: int) -> bool:  # the step into k meets the region's interior, shrunk by τ
        if k == 0:
            return False
        rect = self.world.regions[node.region]
        lo, hi = (rect.x.lo + TOLERANCE, rect.y.lo + TOLERANCE), (rect.x.hi - TOLERANCE, rect.y.hi - TOLERANCE)
        return enters_open_box(self._state(node.robot, k - 1).position, self._state(node.robot, k).position, lo, hi)

    def _in(self, node: ast.In, k: int) -> bool:
        rect, s = self.world.regions[node.region], self._state(node.robot, k)
        return all(
            _RELATIONS[">="](v - iv.lo, TOLERANCE) and _RELATIONS["<="](v - iv.hi, TOLERANCE)
            for v, iv in ((s.x, rect.x), (s.y, rect.y))
        )

    def _relation(self, node: ast.Relation, k: int) -> bool:
        return _RELATIONS[node.op](self._value(node.lhs, k) - self._value(node.rhs, k), _tolerance(node.lhs - node.rhs))

    # ----------------------------------------------------------------- connectives

    def _not(self, node: ast.Not, k: int) -> bool:
        return not self.holds(node.arg, k)

    def _and(self, node: ast.And, k: int) -> bool:
        return self.holds(node.left, k) and self.holds(node.right, k)

    def _or(self, node: ast.Or, k: int) -> bool:
        return self.holds(node.left, k) or self.holds(node.right, k)

    def _implies(self, node: ast.Implies, k: int) -> bool:
        return not self.holds(node.left, k) or self.holds(node.right, k)

    def _iff(self, node: ast.Iff, k: int) -> bool:
        return self.holds(node.left, k) == self.holds(node.right, k)

    # ----------------------------------------------------------------- temporal operators

    def _next(self, node: ast.Next, k: int) -> bool:
        return k < self.last and self.holds(node.arg, k + 1)

    def _prev(self, node: ast.Prev, k: int) -> bool:
        return k > 0 and self.holds(node.arg, k - 1)

    def _last(self, node: ast.Last, k: int) -> bool:
        return self.holds(node.arg, self.last)

    def _always(self, node: ast.Always, k: int) -> bool:
        return all(self.holds(node.arg, i) for i in self._window(k, node.bound))

    def _eventually(self, node: ast.Eventually, k: int) -> bool:
        return any(self.holds(node.arg, i) for i in self._window(k, node.bound))

    def _until(self, node: ast.Until, k: int) -> bool:
        holds, left, right, bound = self.holds, node.left, node.right, node.bound
        if isinstance(left, ast.Task) and bound is None:
            return any(holds(left, i) and any(holds(right, j) for j in self._after(i, None)) for i in range(k, self.last + 1))
        if isinstance(left, ast.Task):  # the window counts from the first time the task is done
            first = next((i for i in range(k, self.last + 1) if holds(left, i)), None)
            return first is not None and any(holds(right, j) for j in self._after(first, bound))
        return any(holds(right, i) and all(holds(left, j) for j in range(k, i)) for i in self._window(k, bound))

    def _since(self, node: ast.Since, k: int) -> bool:
        holds, left, right = self.holds, node.left, node.right
        return any(holds(right, i) and all(holds(left, j) for j in range(i + 1, k + 1)) for i in self._past_window(k, node.bound))

    # ----------------------------------------------------------------- why it fails

    def explain(self, node: ast.Formula, k: int) -> tuple[int, str]:
        """Why a node that is false at k fails: descend to the part that breaks, and its instant."""
        text = format_formula(node)
        match node:
            case ast.And(left, right):
                return self.explain(left if not self.holds(left, k) else right, k)
            case ast.Always(arg, bound):
                failing = next(i for i in self._window(k, bound) if not self.holds(arg, i))
                instant, why = self.explain(arg, failing)
                return instant, f"{text} fails at k={failing}: {why}"
            case ast.Until() if _is_chain(node):
                return self._explain_chain(node, k, None)
            case ast.Task() if k == 0:
                return 0, f"{text} is false at k=0: task atoms are events and no step has ended at instant 0"
        return k, f"{text} is false at k={k}"

    def _explain_chain(self, chain: ast.Until, start: int, previous: tuple[str, int] | None) -> tuple[int, str]:
        """Follow a false task chain to the first task that is not achieved in order."""
        task = format_formula(chain.left)
        achieved = [i for i in range(start, self.last + 1) if self.holds(chain.left, i)]
        if not achieved:
            if previous is None:
                return start, f"task chain: {task} is never achieved" + (f" from k={start}" if start else "")
            return previous[1], f"task chain: {task} is never achieved after {previous[0]} at k={previous[1]}"
        rest, first = chain.right, achieved[0]
        if chain.bound is not None:
            at = ", ".join(map(str, achieved))
            return first, (
                f"task chain: {format_formula(rest)} never holds within [{chain.bound.lo}, "
                f"{chain.bound.hi}] steps after {task} (achieved at k={at})"
            )
        if _is_chain(rest):
            return self._explain_chain(rest, first + 1, (task, first))
        verb = "is never achieved" if isinstance(rest, ast.Task) else "never holds"
        return first, f"task chain: {format_formula(rest)} {verb} after {task} at k={first}"


_MEANINGS: dict[type[ast.Formula], Callable[[Evaluator, Any, int], bool]] = {
    ast.Const: Evaluator._const,
    ast.PickUp: Evaluator._pick_up,
    ast.DropOff: Evaluator._drop_off,
    ast.GoTo: Evaluator._go_to,
    ast.GoHome: Evaluator._go_home,
    ast.Carrying: Evaluator._carrying,
    ast.At: Evaluator._at,
    ast.Home: Evaluator._home,
    ast.Through: Evaluator._through,
    ast.In: Evaluator._in,
    ast.Relation: Evaluator._relation,
    ast.Not: Evaluator._not,
    ast.And: Evaluator._and,
    ast.Or: Evaluator._or,
    ast.Implies: Evaluator._implies,
    ast.Iff: Evaluator._iff,
    ast.Next: Evaluator._next,
    ast.Prev: Evaluator._prev,
    ast.Last: Evaluator._last,
    ast.Always: Evaluator._always,
    ast.Eventually: Evaluator._eventually,
    ast.Until: Evaluator._until,
    ast.Since: Evaluator._since,
}
"""The meaning of each kind of node (ast's concrete classes, each exactly)."""


def check_spec(formula: ast.Formula, trace: Trace, world: World) -> list[Violation]:
    """The mission at instant 0 of the trace: nothing if it holds, else why it fails."""
    evaluator = Evaluator(trace, world)
    if evaluator.holds(formula, 0):
        return []
    instant, why = evaluator.explain(formula, 0)
    return [Violation(instant, "spec", f"the mission is false at k=0: {why}")]


def tasks_on(formula: ast.Formula, trace: Trace, world: World) -> list[tuple[int, str]]:
    """Each task atom of the mission with every instant at which it holds, and every pick-up or drop-off the
    plan makes that no such atom shows (an object set down on the way), as (instant, task) sorted."""
    evaluator = Evaluator(trace, world)
    tasks = {node for node in formula.walk() if isinstance(node, ast.Task)}
    named = {o.id: o.name for o in world.objects if o.name is not None}

    def shown(task: ast.Task) -> str:
        """The task as the mission could write it: an object by its name where the world gives one."""
        if isinstance(task, ast.PickUp | ast.DropOff) and task.obj in named:
            task = replace(task, obj=named[task.obj])
        return format_formula(task)

    held = [(k, task) for task in tasks for k in range(trace.horizon + 1) if evaluator.holds(task, k)]
    several = len(trace.robots) > 1
    for robot, states in trace.robots.items():
        for state in states[1:]:
            kind = {Primitive.PICKUP: ast.PickUp, Primitive.DROPOFF: ast.DropOff}.get(state.primitive)
            if kind is None or state.object is None:
                continue
            shows = any(
                k == state.k and isinstance(t, kind) and t.obj == state.object and t.robot in (None, robot) for k, t in held
            )
            if not shows:
                held.append((state.k, kind(state.object, robot=robot if several else None)))
    return sorted({(k, shown(task)) for k, task in held})
