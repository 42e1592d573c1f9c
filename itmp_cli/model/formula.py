"""The mission formula as literals and rows (docs/encoding.md, "The formula").

The formula is brought to negation normal form on the fly (a polarity travels down the tree), so
every subformula needs only the one-sided linearisation "literal true => subformula holds": the
slides' AND/OR/NOT/implication constructions, each used in the one direction that matters.
"""

from __future__ import annotations

import sys

from ..spec import ast
from ..world import World
from .auxiliaries import Auxiliaries
from .core import LinExpr, Literal, Model, VarKind, eq, ge, le
from .desugar import StepIs, desugar
from .dynamics import Fleet, step_kind

TOLERANCE = 0.01
"""τ of docs/semantics.md: the checker's slack on every comparison (a test keeps the two equal)."""
MARGIN = 2 * TOLERANCE
"""How far the encoder keeps strict relations from their threshold, so rounding cannot flip them."""

Lit = Literal | bool
"""A literal, or a constant already decided while encoding."""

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


def _difference(expr: LinExpr) -> bool:
    """Whether the continuous part of ``expr`` is a multiple of one variable or of a difference of two:
    the rows that keep a fixed-binaries model a network (difference) system."""
    continuous = [c for v, c in expr.terms if v.kind is VarKind.CONTINUOUS]
    return len(continuous) <= 1 or (len(continuous) == 2 and continuous[0] == -continuous[1])


def _window(lo: int, hi: int, K: int) -> range:
    return range(max(lo, 0), min(hi, K) + 1)


class FormulaEncoder:
    """Literals for subformulas at instants, cached so a shared subformula is encoded once."""

    def __init__(self, model: Model, world: World, fleet: Fleet, auxiliaries: Auxiliaries):
        self.model, self.world, self.fleet, self.auxiliaries = model, world, fleet, auxiliaries
        self._cache: dict[tuple[ast.Formula, int, bool], Lit] = {}

    def assert_mission(self, formula: ast.Formula) -> None:
        """Require the formula at instant 0. Deep formulas recurse deeply, so the limit is raised here."""
        core = desugar(formula, self.world)
        limit = sys.getrecursionlimit()
        sys.setrecursionlimit(max(limit, 10_000 + 20 * self.fleet.K))
        try:
            root = self.lit(core, 0, True)
        finally:
            sys.setrecursionlimit(limit)
        if root is True:
            return
        # False: the empty clause, as the mission is false on every trace of this horizon
        self.model.clause([] if root is False else [root])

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
        self.auxiliaries.derived.append((z.var, lambda values: combine(lit.value(values) for lit in lits)))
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
        if isinstance(f, (ast.Always, ast.Eventually, ast.Until, ast.Since)):
            return self._unbounded(f, k, pos) if f.bound is None else self._bounded(f, k, pos)
        return self._instant(f, k, pos)

    def _or(self, pos: bool, parts: list[Lit]) -> Lit:
        """'or' under positive polarity, 'and' under negative."""
        return self._junction(pos, parts)

    def _and(self, pos: bool, parts: list[Lit]) -> Lit:
        return self._junction(not pos, parts)

    def _instant(self, f: ast.Formula, k: int, pos: bool) -> Lit:
        """Atoms, Boolean connectives and the one-step operators."""
        K = self.fleet.K
        match f:
            case ast.Const(value):
                return value == pos
            case StepIs(kind, obj, robot):
                if k == 0:
                    return not pos
                return Literal(self.fleet.robot(robot).step[k][step_kind(kind, obj)], pos)
            case ast.Carrying(obj, robot):
                return Literal(self.fleet.robot(robot or "").carry[obj][k], pos)
            case ast.Relation(lhs, op, rhs):
                return self._relation(lhs - rhs, op if pos else _COMPLEMENT[op], k)
            case ast.Not(arg):
                return self.lit(arg, k, not pos)
            case ast.And(a, b):
                return self._and(pos, [self.lit(a, k, pos), self.lit(b, k, pos)])
            case ast.Or(a, b):
                return self._or(pos, [self.lit(a, k, pos), self.lit(b, k, pos)])
            case ast.Next(arg):
                return self.lit(arg, k + 1, pos) if k < K else not pos
            case ast.Prev(arg):
                return self.lit(arg, k - 1, pos) if k > 0 else not pos
            case ast.Last(arg):
                return self.lit(arg, K, pos)
        raise TypeError(f"cannot encode {f!r}")

    def _unbounded(self, f: ast.Always | ast.Eventually | ast.Until | ast.Since, k: int, pos: bool) -> Lit:
        """The unbounded temporal operators, by their one-step unfolding (the trace ends at K, starts at 0)."""
        K = self.fleet.K
        match f:
            case ast.Always(arg):
                rest = self.lit(f, k + 1, pos) if k < K else pos
                return self._and(pos, [self.lit(arg, k, pos), rest])
            case ast.Eventually(arg):
                rest = self.lit(f, k + 1, pos) if k < K else not pos
                return self._or(pos, [self.lit(arg, k, pos), rest])
            case ast.Until(a, b):
                if k == K:
                    return self.lit(b, k, pos)
                return self._or(pos, [self.lit(b, k, pos), self._and(pos, [self.lit(a, k, pos), self.lit(f, k + 1, pos)])])
            case ast.Since(a, b):
                if k == 0:
                    return self.lit(b, k, pos)
                return self._or(pos, [self.lit(b, k, pos), self._and(pos, [self.lit(a, k, pos), self.lit(f, k - 1, pos)])])
        raise TypeError(f"cannot encode {f!r}")

    def _bounded(self, f: ast.Always | ast.Eventually | ast.Until | ast.Since, k: int, pos: bool) -> Lit:
        """The bounded temporal operators, spelt out over their window of instants."""
        K, bound = self.fleet.K, f.bound
        match f:
            case ast.Always(arg):
                return self._and(pos, [self.lit(arg, i, pos) for i in _window(k + bound.lo, k + bound.hi, K)])
            case ast.Eventually(arg):
                return self._or(pos, [self.lit(arg, i, pos) for i in _window(k + bound.lo, k + bound.hi, K)])
            case ast.Until(a, b):
                return self._or(
                    pos,
                    [
                        self._and(pos, [self.lit(b, i, pos)] + [self.lit(a, j, pos) for j in range(k, i)])
                        for i in _window(k + bound.lo, k + bound.hi, K)
                    ],
                )
            case ast.Since(a, b):
                return self._or(
                    pos,
                    [
                        self._and(pos, [self.lit(b, i, pos)] + [self.lit(a, j, pos) for j in range(i + 1, k + 1)])
                        for i in _window(k - bound.hi, k - bound.lo, K)
                    ],
                )
        raise TypeError(f"cannot encode {f!r}")

    def _read(self, var: ast.StateVar, k: int) -> LinExpr:
        st = self.fleet if var.obj is not None else self.fleet.robot(var.robot)
        match var.name:
            case "x":
                return LinExpr.of(st.x[k])
            case "y":
                return LinExpr.of(st.y[k])
            case "theta":
                return st.theta[k]
            case "obj.x":
                return LinExpr.of(st.ox[var.obj][k])
            case "obj.y":
                return LinExpr.of(st.oy[var.obj][k])
        raise ValueError(f"unknown state variable {var}")

    def _relation(self, term: ast.LinTerm, op: str, k: int) -> Lit:
        """A literal implying ``term op 0`` at ``k``, with the encoder's safety margin."""
        expr = LinExpr.of(term.const)
        for shifted, coef in term.coefs:
            at = k
            for run in shifted.shifts:  # outermost first, each clamped to the trace (its stutter)
                at = min(max(at + run, 0), self.fleet.K)
            expr = expr + self._read(shifted.var, at) * coef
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
        self.auxiliaries.derived.append((z.var, constraint.holds))
        self.model.implies(z, constraint)
        return z
