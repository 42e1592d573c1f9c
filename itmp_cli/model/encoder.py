"""Mission + world + horizon -> solver-neutral model (docs/encoding.md explains each part).

The formula is brought to negation normal form on the fly (a polarity travels
down the tree), so every subformula needs only the one-sided linearisation
"literal true => subformula holds": the slides' AND/OR/NOT/implication
constructions, each used in the one direction that matters.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass

from ..geometry import side_rule_holds
from ..plan import Waypoint
from ..spec import ast
from ..world import World, normalise_heading, pose_offset
from .core import Constraint, LinExpr, Literal, Model, Var, VarKind, eq, ge, le

TOLERANCE = 0.01
"""τ of docs/semantics.md: the checker's slack on every comparison."""
MARGIN = 2 * TOLERANCE
"""How far the encoder keeps strict relations from their threshold, so rounding cannot flip them."""

GOTO, STAY, PICKUP, DROPOFF = "GoTo", "Stay", "PickUp", "DropOff"

Lit = Literal | bool
"""A literal, or a constant already decided while encoding."""


@dataclass(frozen=True)
class StepIs(ast.Formula):
    """Internal atom: the step that ends at the instant is primitive ``kind`` (on ``obj``)."""

    kind: str
    obj: int | None = None


def _rel(var: str, obj: int | None, op: str, value: float) -> ast.Relation:
    term = ast.LinTerm.of({ast.Shifted(ast.StateVar(var, obj)): 1.0})
    return ast.Relation(term, op, ast.LinTerm.constant(value))


def _at(x_var: str, y_var: str, obj: int | None, p: tuple[float, float]) -> ast.Formula:
    return ast.And(_rel(x_var, obj, "=", p[0]), _rel(y_var, obj, "=", p[1]))


def desugar(f: ast.Formula, world: World) -> ast.Formula:
    """Rewrite to the core language: tasks and places become steps and relations, chains become F."""
    d = lambda g: desugar(g, world)  # noqa: E731
    match f:
        case ast.PickUp(obj):
            return StepIs(PICKUP, obj)
        case ast.DropOff(obj, None):
            return StepIs(DROPOFF, obj)
        case ast.DropOff(obj, target):
            return ast.And(StepIs(DROPOFF, obj), _at("obj.x", "obj.y", obj, world.point(ast.place(target))))
        case ast.GoTo(target):
            return ast.And(StepIs(GOTO), _at("x", "y", None, world.point(ast.place(target))))
        case ast.GoHome():
            return ast.And(StepIs(GOTO), _at("x", "y", None, world.robot.home_point))
        case ast.At(target):
            return _at("x", "y", None, world.point(ast.place(target)))
        case ast.Home():
            return _at("x", "y", None, world.robot.home_point)
        case ast.In(name):
            r = world.regions[name]
            return ast.And(
                ast.And(_rel("x", None, ">=", r.x.lo), _rel("x", None, "<=", r.x.hi)),
                ast.And(_rel("y", None, ">=", r.y.lo), _rel("y", None, "<=", r.y.hi)),
            )
        case ast.Until(left, right, bound) if isinstance(left, ast.Task):
            later = ast.Next(ast.Eventually(d(right))) if bound is None else ast.Eventually(d(right), bound)
            return ast.Eventually(ast.And(d(left), later))
        case ast.Implies(a, b):
            return ast.Or(ast.Not(d(a)), d(b))
        case ast.Iff(a, b):
            da, db = d(a), d(b)
            return ast.Or(ast.And(da, db), ast.And(ast.Not(da), ast.Not(db)))
        case ast.Unary():
            return type(f)(**{**f.__dict__, "arg": d(f.arg)})
        case ast.Binary():
            return type(f)(**{**f.__dict__, "left": d(f.left), "right": d(f.right)})
    return f


_COMPLEMENT = {"<": ">=", "<=": ">", "=": "!=", "!=": "=", ">=": "<", ">": "<="}


def _decide(value: float, op: str) -> bool:
    """The τ relation table of docs/semantics.md for ``value op 0``."""
    return {
        "<=": value <= TOLERANCE,
        ">": value > TOLERANCE,
        ">=": value >= -TOLERANCE,
        "<": value < -TOLERANCE,
        "=": abs(value) <= TOLERANCE,
        "!=": abs(value) > TOLERANCE,
    }[op]


FORMULATIONS = ("tight", "eager", "slides")
"""``tight`` (default): obstacles added lazily, only those a plan runs into (docs/encoding.md).
``eager``: every obstacle-step pair up front. ``slides``: eager, with the source slides' one global
big-M for every implication; kept selectable so the benchmarks show what each improvement buys."""
SLIDES_BIG_M = 1e6


class Encoding:
    """The model of one horizon, with handles to read a plan back from a solution."""

    def __init__(self, formula: ast.Formula, world: World, horizon: int, objects: list[int], formulation: str = "tight"):
        if horizon < 1:
            raise ValueError("the horizon must be at least 1")
        if formulation not in FORMULATIONS:
            raise ValueError(f"unknown formulation {formulation!r}")
        self.formulation = formulation
        self.world = world
        self.K = horizon
        self.objects = objects
        self.headings = world.headings()
        self.model = Model(global_big_m=SLIDES_BIG_M if formulation == "slides" else None, grid_exact=True)
        self._cache: dict[tuple[ast.Formula, int, bool], Lit] = {}
        # What each auxiliary variable stands for, so a start can be completed from a trace.
        self._sides: list[list[tuple[Var, list[Constraint]]]] = []
        self._absolute: list[tuple[Var, LinExpr]] = []
        self._derived: list[tuple[Var, Callable[[dict[Var, float]], bool]]] = []
        self.obstacles = dict(world.inflated_obstacles())
        self.active: set[str] = set()
        """Obstacles whose side-rule rows are in the model; lazily grown in the tight formulation."""
        self.start_plan: list[Waypoint] | None = None
        """A plan of this horizon to start the solver from (kept to rebuild the start as rows are added)."""
        self._dynamics()
        if formulation != "tight":
            for name in self.obstacles:
                self.add_obstacle(name)
        self.motion = self._manhattan()
        core = desugar(formula, world)
        limit = sys.getrecursionlimit()
        sys.setrecursionlimit(max(limit, 10_000 + 20 * horizon))
        try:
            root = self.lit(core, 0, True)
        finally:
            sys.setrecursionlimit(limit)
        self._assert(root)

    # ------------------------------------------------------------------ state and dynamics

    def _dynamics(self) -> None:
        m, w, K = self.model, self.world, self.K
        ws, c = w.workspace, w.robot.clearance
        start = w.robot.start
        self.x = [m.var(f"x_{k}", ws.x.lo, ws.x.hi) for k in range(K + 1)]
        self.y = [m.var(f"y_{k}", ws.y.lo, ws.y.hi) for k in range(K + 1)]
        m.add(eq(self.x[0], start[0]))
        m.add(eq(self.y[0], start[1]))
        self.h = [[m.binary(f"heading_{k}_{int(t)}") for t in self.headings] for k in range(K + 1)]
        for k in range(K + 1):
            m.add(eq(LinExpr.build((v, 1.0) for v in self.h[k]), 1))
        start_heading = self.headings.index(normalise_heading(w.robot.heading))
        m.add(eq(self.h[0][start_heading], 1))
        self.theta = [LinExpr.build(zip(self.h[k], self.headings)) for k in range(K + 1)]

        kinds = [GOTO, STAY] + [f"{p}_{j}" for j in self.objects for p in (PICKUP, DROPOFF)]
        self.step = [None] + [{kind: m.binary(f"{kind}_{s}") for kind in kinds} for s in range(1, K + 1)]
        for s in range(1, K + 1):
            m.add(eq(LinExpr.build((v, 1.0) for v in self.step[s].values()), 1))
            not_moving = ~Literal(self.step[s][GOTO])
            m.implies(not_moving, eq(self.x[s], self.x[s - 1]))
            m.implies(not_moving, eq(self.y[s], self.y[s - 1]))
            for i in range(len(self.headings)):
                m.implies(not_moving, eq(self.h[s][i], self.h[s - 1][i]))

        self.carry = {j: [m.binary(f"carry_{j}_{k}") for k in range(K + 1)] for j in self.objects}
        self.ox: dict[int, list[Var]] = {}
        self.oy: dict[int, list[Var]] = {}
        offsets = [pose_offset(w.robot.size, t) for t in self.headings]
        for j in self.objects:
            o = w.object(j)
            px, py = o.position
            self.ox[j] = [m.var(f"obj_{j}_x_{k}", min(ws.x.lo - c, px), max(ws.x.hi + c, px)) for k in range(K + 1)]
            self.oy[j] = [m.var(f"obj_{j}_y_{k}", min(ws.y.lo - c, py), max(ws.y.hi + c, py)) for k in range(K + 1)]
            m.add(eq(self.ox[j][0], px))
            m.add(eq(self.oy[j][0], py))
            m.add(eq(self.carry[j][0], 0))
            forbidden = [i for i, t in enumerate(self.headings) if t not in o.approach]
            for k in range(K + 1):
                front_x = LinExpr.build([(self.x[k], 1.0)] + [(self.h[k][i], offsets[i][0]) for i in range(len(offsets))])
                front_y = LinExpr.build([(self.y[k], 1.0)] + [(self.h[k][i], offsets[i][1]) for i in range(len(offsets))])
                carried = Literal(self.carry[j][k])
                m.implies(carried, eq(self.ox[j][k], front_x))
                m.implies(carried, eq(self.oy[j][k], front_y))
                if k == K:
                    continue
                s = k + 1
                pick, drop = self.step[s][f"{PICKUP}_{j}"], self.step[s][f"{DROPOFF}_{j}"]
                # carrying flow: a pick-up adds j, a drop-off removes it; nothing else changes it
                m.add(eq(LinExpr.build([(self.carry[j][s], 1.0), (self.carry[j][k], -1.0), (pick, -1.0), (drop, 1.0)]), 0))
                # posed in front of j, facing it from an allowed heading
                m.implies(Literal(pick), eq(self.ox[j][k], front_x))
                m.implies(Literal(pick), eq(self.oy[j][k], front_y))
                if forbidden:
                    m.add(le(LinExpr.build([(self.h[k][i], 1.0) for i in forbidden] + [(pick, 1.0), (drop, 1.0)]), 1))
                # an object not carried after the step did not move during it
                m.implies(~Literal(self.carry[j][s]), eq(self.ox[j][s], self.ox[j][k]))
                m.implies(~Literal(self.carry[j][s]), eq(self.oy[j][s], self.oy[j][k]))
        for k in range(K + 1):
            if self.objects:
                m.add(le(LinExpr.build((self.carry[j][k], 1.0) for j in self.objects), 1))

    def add_obstacle(self, name: str) -> None:
        """Side rule for one obstacle: both ends of every step on one side of it, inflated."""
        m, ws, r = self.model, self.world.workspace, self.obstacles[name]
        if name in self.active:
            return
        self.active.add(name)
        if r.x.hi <= ws.x.lo or r.x.lo >= ws.x.hi or r.y.hi <= ws.y.lo or r.y.lo >= ws.y.hi:
            return  # entirely outside the workspace: no pose can reach its interior
        for s in range(1, self.K + 1):
            sides = []
            for side, (coords, bound, below) in {
                "left": (self.x, r.x.lo, True),
                "right": (self.x, r.x.hi, False),
                "below": (self.y, r.y.lo, True),
                "above": (self.y, r.y.hi, False),
            }.items():
                ends = [le(coords[s - 1], bound), le(coords[s], bound)] if below else [ge(coords[s - 1], bound), ge(coords[s], bound)]
                if any(c.never_true() for c in ends):
                    continue
                b = m.binary(f"side_{name}_{side}_{s}")
                for c in ends:
                    m.implies(Literal(b), c)
                sides.append((b, ends))
            m.clause(Literal(b) for b, _ in sides)
            self._sides.append(sides)

    def collisions(self, values: dict[Var, float]) -> list[str]:
        """Obstacles not yet in the model whose side rule some step of the solution breaks, sorted.

        Testing the side rule, not mere contact, makes the lazy model converge to the eager one:
        the answer (a plan, or none) is then the eager model's whatever path the solver took.
        """
        hits = set()
        for s in range(1, self.K + 1):
            a = (values[self.x[s - 1]], values[self.y[s - 1]])
            b = (values[self.x[s]], values[self.y[s]])
            hits.update(name for name, r in self.obstacles.items() if name not in self.active and not side_rule_holds(a, b, r))
        return sorted(hits)

    def _manhattan(self) -> LinExpr:
        """Σ |Δx| + |Δy| through one auxiliary per axis and step."""
        m, ws = self.model, self.world.workspace
        total = LinExpr()
        for s in range(1, self.K + 1):
            for axis, coords, span in (("x", self.x, ws.x.hi - ws.x.lo), ("y", self.y, ws.y.hi - ws.y.lo)):
                d = m.var(f"d{axis}_{s}", 0.0, span)
                self._absolute.append((d, coords[s] - coords[s - 1]))
                m.add(ge(d, coords[s] - coords[s - 1]))
                m.add(ge(d, coords[s - 1] - coords[s]))
                total = total + d
        return total

    def euclidean_lengths(self, directions: int) -> LinExpr:
        """Σ L_s with each L_s an outer polygonal approximation of the step's Euclidean length.

        ``L_s ≥ u·Δp`` for unit vectors u at ``directions`` evenly spaced angles: then
        ``cos(π/directions)·‖Δp‖ ≤ L_s ≤ ‖Δp‖`` at the optimum, so Σ L_s is a lower bound;
        ``add_length_cut`` tightens it along any further direction.
        """
        m, ws = self.model, self.world.workspace
        span = math.hypot(ws.x.hi - ws.x.lo, ws.y.hi - ws.y.lo)
        self.lengths = [m.var(f"len_{s}", 0.0, span) for s in range(1, self.K + 1)]
        m.grid_exact = False  # the cuts' cos/sin coefficients put the optimum off any grid
        self._cut_angles: set[float] = set()
        for i in range(directions):
            self.add_length_cut(2 * math.pi * i / directions)
        return LinExpr.build((v, 1.0) for v in self.lengths)

    def add_length_cut(self, angle: float) -> bool:
        """Add ``L_s ≥ (cos a, sin a)·Δp_s`` for every step; False if that direction is already cut."""
        key = round(math.fmod(angle + 2 * math.pi, 2 * math.pi), 9)
        if key in self._cut_angles:
            return False
        self._cut_angles.add(key)
        c, sn = math.cos(angle), math.sin(angle)
        for s, length in enumerate(self.lengths, start=1):
            self.model.add(ge(length, (self.x[s] - self.x[s - 1]) * c + (self.y[s] - self.y[s - 1]) * sn))
        return True

    def moving_steps(self) -> LinExpr:
        """Number of GoTo steps: the waypoints of the plan."""
        return LinExpr.build((self.step[s][GOTO], 1.0) for s in range(1, self.K + 1))

    def steps_of(self, values: dict[Var, float]) -> list[tuple[float, float]]:
        """The displacement (Δx, Δy) of every step of a solution."""
        return [(values[self.x[s]] - values[self.x[s - 1]], values[self.y[s]] - values[self.y[s - 1]]) for s in range(1, self.K + 1)]

    def trace(self, values: dict[Var, float]) -> list[Waypoint]:
        """Read the plan's waypoints back from a solution."""
        points: list[Waypoint] = []
        for k in range(self.K + 1):
            heading = self.headings[max(range(len(self.headings)), key=lambda i: values[self.h[k][i]])]
            carrying = next((j for j in self.objects if values[self.carry[j][k]] > 0.5), None)
            objects = {j: (values[self.ox[j][k]], values[self.oy[j][k]]) for j in self.objects}
            for o in self.world.objects:
                objects.setdefault(o.id, o.position)
            pose = (values[self.x[k]], values[self.y[k]])
            primitive, obj, target = "Start", None, None
            if k > 0:
                kind = max(self.step[k], key=lambda name: values[self.step[k][name]])
                primitive, _, suffix = kind.partition("_")
                obj = int(suffix) if suffix else None
                if primitive == GOTO:
                    target = pose
                elif obj is not None:
                    target = objects[obj]
            points.append(Waypoint(k, primitive, pose[0], pose[1], heading, carrying, objects, obj, target))
        return points

    def start_from(self, waypoints: list[Waypoint]) -> dict[Var, float] | None:
        """A full assignment of the model that realises ``waypoints``, or None if the model rejects it.

        Primary variables come from the trace; every auxiliary one is set to what it stands for, in
        creation order (a connective's parts exist before it).
        """
        if len(waypoints) != self.K + 1:
            return None
        values: dict[Var, float] = {v: 0.0 for v in self.model.variables}
        for k, w in enumerate(waypoints):
            values[self.x[k]], values[self.y[k]] = w.x, w.y
            if w.theta not in self.headings:
                return None
            values[self.h[k][self.headings.index(w.theta)]] = 1.0
            for j in self.objects:
                values[self.carry[j][k]] = 1.0 if w.carrying == j else 0.0
                values[self.ox[j][k]], values[self.oy[j][k]] = w.objects[j]
            if k > 0:
                kind = w.primitive if w.object is None else f"{w.primitive}_{w.object}"
                if kind not in self.step[k]:
                    return None
                values[self.step[k][kind]] = 1.0
        for d, expr in self._absolute:
            values[d] = abs(expr.value(values))
        for sides in self._sides:
            chosen = next((b for b, ends in sides if all(c.holds(values) for c in ends)), None)
            if chosen is None:
                return None
            values[chosen] = 1.0
        for var, holds in self._derived:
            values[var] = 1.0 if holds(values) else 0.0
        return values if self.model.satisfied_by(values) else None

    # ------------------------------------------------------------------ formulas

    def _assert(self, lit: Lit) -> None:
        if lit is True:
            return
        if lit is False:
            self.model.clause([])  # the empty clause: the mission is false on every trace of this horizon
            return
        self.model.clause([lit])

    def _junction(self, is_or: bool, parts: list[Lit]) -> Lit:
        """A literal that implies the conjunction or disjunction of ``parts``."""
        absorbing = is_or  # True absorbs a disjunction, False a conjunction
        lits: list[Literal] = []
        for p in parts:
            if p is absorbing:
                return absorbing
            if p is not (not absorbing):
                lits.append(p)
        if not lits:
            return not absorbing
        if len(lits) == 1:
            return lits[0]
        z = Literal(self.model.binary(f"{'or' if is_or else 'and'}_{len(self.model.variables)}"))
        combine = any if is_or else all
        self._derived.append((z.var, lambda values: combine(lit.value(values) for lit in lits)))
        if is_or:
            self.model.clause([~z, *lits])
        else:
            for lit in lits:
                self.model.clause([~z, lit])
        return z

    def lit(self, f: ast.Formula, k: int, positive: bool) -> Lit:
        """A literal that, when true, makes ``f`` hold at ``k`` (or fail, when not ``positive``)."""
        key = (f, k, positive)
        if key not in self._cache:
            self._cache[key] = self._encode(f, k, positive)
        return self._cache[key]

    def _encode(self, f: ast.Formula, k: int, pos: bool) -> Lit:
        K = self.K
        any_of = lambda parts: self._junction(pos, parts)  # noqa: E731  'or' under positive polarity
        all_of = lambda parts: self._junction(not pos, parts)  # noqa: E731
        match f:
            case ast.Const(value):
                return value == pos
            case StepIs(kind, obj):
                if k == 0:
                    return not pos
                var = self.step[k][kind if obj is None else f"{kind}_{obj}"]
                return Literal(var, pos)
            case ast.Carrying(obj):
                return Literal(self.carry[obj][k], pos)
            case ast.Relation(lhs, op, rhs):
                return self._relation(lhs - rhs, op if pos else _COMPLEMENT[op], k)
            case ast.Not(arg):
                return self.lit(arg, k, not pos)
            case ast.And(a, b):
                return all_of([self.lit(a, k, pos), self.lit(b, k, pos)])
            case ast.Or(a, b):
                return any_of([self.lit(a, k, pos), self.lit(b, k, pos)])
            case ast.Next(arg):
                return self.lit(arg, k + 1, pos) if k < K else not pos
            case ast.Prev(arg):
                return self.lit(arg, k - 1, pos) if k > 0 else not pos
            case ast.Last(arg):
                return self.lit(arg, K, pos)
            case ast.Always(arg, None):
                rest = self.lit(f, k + 1, pos) if k < K else pos
                return all_of([self.lit(arg, k, pos), rest])
            case ast.Eventually(arg, None):
                rest = self.lit(f, k + 1, pos) if k < K else not pos
                return any_of([self.lit(arg, k, pos), rest])
            case ast.Always(arg, bound):
                return all_of([self.lit(arg, i, pos) for i in _window(k + bound.lo, k + bound.hi, K)])
            case ast.Eventually(arg, bound):
                return any_of([self.lit(arg, i, pos) for i in _window(k + bound.lo, k + bound.hi, K)])
            case ast.Until(a, b, None):
                if k == K:
                    return self.lit(b, k, pos)
                return any_of([self.lit(b, k, pos), all_of([self.lit(a, k, pos), self.lit(f, k + 1, pos)])])
            case ast.Since(a, b, None):
                if k == 0:
                    return self.lit(b, k, pos)
                return any_of([self.lit(b, k, pos), all_of([self.lit(a, k, pos), self.lit(f, k - 1, pos)])])
            case ast.Until(a, b, bound):
                return any_of([
                    all_of([self.lit(b, i, pos)] + [self.lit(a, j, pos) for j in range(k, i)])
                    for i in _window(k + bound.lo, k + bound.hi, K)
                ])
            case ast.Since(a, b, bound):
                return any_of([
                    all_of([self.lit(b, i, pos)] + [self.lit(a, j, pos) for j in range(i + 1, k + 1)])
                    for i in _window(k - bound.hi, k - bound.lo, K)
                ])
        raise TypeError(f"cannot encode {f!r}")

    def _read(self, var: ast.StateVar, k: int) -> LinExpr:
        match var.name:
            case "x":
                return LinExpr.of(self.x[k])
            case "y":
                return LinExpr.of(self.y[k])
            case "theta":
                return self.theta[k]
            case "obj.x":
                return LinExpr.of(self.ox[var.obj][k])
            case "obj.y":
                return LinExpr.of(self.oy[var.obj][k])
        raise ValueError(f"unknown state variable {var}")

    def _relation(self, term: ast.LinTerm, op: str, k: int) -> Lit:
        """A literal implying ``term op 0`` at ``k``, with the encoder's safety margin."""
        expr = LinExpr.of(term.const)
        for shifted, coef in term.coefs:
            expr = expr + self._read(shifted.var, min(max(k + shifted.shift, 0), self.K)) * coef
        if not expr.terms:
            return _decide(expr.const, op)
        if not _difference(expr):
            self.model.grid_exact = False
        if op == "!=":
            return self._junction(True, [self._relation(term, "<", k), self._relation(term, ">", k)])
        margin = MARGIN * max(1.0, sum(abs(c) for _, c in term.coefs))  # as the checker's scaled τ
        constraint = {
            "<=": le(expr, 0),
            "<": le(expr, -margin),
            ">=": ge(expr, 0),
            ">": ge(expr, margin),
            "=": eq(expr, 0),
        }[op]
        if constraint.always_true():
            return True
        if constraint.never_true():
            return False
        z = Literal(self.model.binary(f"rel_{len(self.model.variables)}"))
        self._derived.append((z.var, constraint.holds))
        self.model.implies(z, constraint)
        return z


def _difference(expr: LinExpr) -> bool:
    """Whether the continuous part of ``expr`` is a multiple of one variable or of a difference of two:
    the rows that keep a fixed-binaries model a network (difference) system."""
    continuous = [c for v, c in expr.terms if v.kind is VarKind.CONTINUOUS]
    return len(continuous) <= 1 or (len(continuous) == 2 and continuous[0] == -continuous[1])


def _window(lo: int, hi: int, K: int) -> range:
    return range(max(lo, 0), min(hi, K) + 1)
