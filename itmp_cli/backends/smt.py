"""SMT lowering to Z3: implications and clauses stay logical, so no big-M is needed.

Binaries become Booleans. A constraint over binaries only becomes a pseudo-Boolean
term, so Z3 reasons about it with its SAT core instead of through arithmetic;
a Boolean enters a mixed linear expression as ``If(b, c, 0)``. Coefficients and
bounds are exact rationals (the shortest decimal of each float), so an equality
of the model holds exactly in Z3's answer.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from fractions import Fraction
from pathlib import Path

import z3

from ..errors import InputError
from ..model.core import Constraint, LinExpr, Literal, Model, Sense, Var, VarKind
from .base import Result, Status, elapsed_ms

_COMPARE = {
    Sense.LE: lambda a, b: a <= b,
    Sense.GE: lambda a, b: a >= b,
    Sense.EQ: lambda a, b: a == b,
}


def _exact(value: float) -> Fraction:
    """The rational the float was written as (0.1 is 1/10, not the nearest binary fraction)."""
    return Fraction(repr(value))


class Lowering:
    """The Z3 terms for a model: one constant per variable and the assertions."""

    def __init__(self, model: Model):
        self.bools: dict[Var, z3.BoolRef] = {}
        self.reals: dict[Var, z3.ArithRef] = {}
        # Z3 identifies constants by name: two model variables of one name must not merge
        repeated = {n for n, count in Counter(v.name for v in model.variables).items() if count > 1}
        self.assertions: list[z3.BoolRef] = []
        for v in model.variables:
            name = f"{v.name}#{v.index}" if v.name in repeated else v.name
            if v.kind is VarKind.BINARY:
                self.bools[v] = z3.Bool(name)
            else:
                x = self.reals[v] = z3.Real(name)
                lo, hi = z3.RealVal(_exact(v.lo)), z3.RealVal(_exact(v.hi))
                self.assertions.append(x == lo if v.lo == v.hi else z3.And(lo <= x, x <= hi))
        self.assertions += [self.constraint(c) for c in model.constraints]
        self.assertions += [z3.Implies(self.literal(i.literal), self.constraint(i.constraint)) for i in model.implications]
        self.assertions += [self._clause(c.literals) for c in model.clauses]

    def literal(self, lit: Literal) -> z3.BoolRef:
        b = self.bools[lit.var]
        return b if lit.positive else z3.Not(b)

    def _clause(self, literals: tuple[Literal, ...]) -> z3.BoolRef:
        if not literals:
            return z3.BoolVal(False)
        return self.literal(literals[0]) if len(literals) == 1 else z3.Or([self.literal(lit) for lit in literals])

    def _sum(self, terms: list[tuple[Var, Fraction]]) -> z3.ArithRef:
        """``sum(c v)``; a Boolean counts as 0 or 1."""
        return z3.Sum([self._term(v, c) for v, c in terms] or [z3.RealVal(0)])

    def _term(self, v: Var, c: Fraction) -> z3.ArithRef:
        if v in self.bools:
            return z3.If(self.bools[v], z3.RealVal(c), z3.RealVal(0))
        return self.reals[v] if c == 1 else z3.RealVal(c) * self.reals[v]

    def linear(self, expr: LinExpr) -> z3.ArithRef:
        return self._sum([(v, _exact(c)) for v, c in expr.terms]) + z3.RealVal(_exact(expr.const))

    def constraint(self, con: Constraint) -> z3.BoolRef:
        terms = [(v, _exact(c)) for v, c in con.expr.terms]
        if terms and all(v in self.bools and c.denominator == 1 for v, c in terms):
            return self._pseudo_boolean(terms, -_exact(con.expr.const), con.sense)
        return _COMPARE[con.sense](self._sum(terms), z3.RealVal(-_exact(con.expr.const)))

    def _pseudo_boolean(self, terms: list[tuple[Var, Fraction]], rhs: Fraction, sense: Sense) -> z3.BoolRef:
        """``sum(c b) (sense) rhs`` over Booleans with integral c, as positive weights on literals.

        A negative ``c b`` is rewritten ``c + |c| (not b)``, which moves ``c`` to the right-hand side.
        """
        weighted: list[tuple[z3.BoolRef, int]] = []
        for v, c in terms:
            b = self.bools[v]
            if c > 0:
                weighted.append((b, int(c)))
            else:
                weighted.append((z3.Not(b), int(-c)))
                rhs -= c
        if sense is Sense.LE:
            bound = math.floor(rhs)
        elif sense is Sense.GE:
            bound = math.ceil(rhs)
        elif rhs.denominator != 1:
            return z3.BoolVal(False)
        else:
            bound = int(rhs)
        holds = _COMPARE[sense]
        if len(weighted) == 1:  # a single literal: true, false, it, or its negation
            lit, w = weighted[0]
            when_true, when_false = holds(w, bound), holds(0, bound)
            if when_true == when_false:
                return z3.BoolVal(when_true)
            return lit if when_true else z3.Not(lit)
        if len(weighted) == 2 and sense is Sense.EQ and weighted[0][1] == weighted[1][1] == bound:
            return z3.Xor(weighted[0][0], weighted[1][0])  # exactly one: ``a = b`` once normalised
        if sense is Sense.LE:
            return z3.PbLe(weighted, bound)
        if sense is Sense.GE:
            return z3.PbGe(weighted, bound)
        return z3.PbEq(weighted, bound)

    def values(self, answer: z3.ModelRef) -> dict[Var, float]:
        """Every model variable's value in ``answer``; Booleans as 0.0/1.0, reals rounded from exact rationals."""
        out: dict[Var, float] = {}
        for v, b in self.bools.items():
            out[v] = 1.0 if z3.is_true(answer.eval(b, model_completion=True)) else 0.0
        for v, x in self.reals.items():
            out[v] = float(answer.eval(x, model_completion=True).as_fraction())
        return out

    def satisfied_by(self, answer: z3.ModelRef) -> bool:
        return all(z3.is_true(answer.eval(a, model_completion=True)) for a in self.assertions)


def status_for(answer: z3.CheckSatResult, optimise: bool, has_model: bool) -> Status:
    """Z3's answer as a status: only a finished ``sat`` of the optimiser is a proven optimum.

    After a limit Z3 says ``unknown``; the optimiser may still hold the best model found so far.
    """
    if answer == z3.sat:
        return Status.OPTIMAL if optimise else Status.FEASIBLE
    if answer == z3.unsat:
        return Status.INFEASIBLE
    return Status.FEASIBLE if has_model else Status.NO_SOLUTION


class SmtBackend:
    """Z3: ``Optimize`` to minimise, a plain ``Solver`` when any plan will do."""

    name = "z3"
    export_suffixes = (".smt2",)

    def solve(self, model: Model, *, time_limit: float | None, optimise: bool) -> Result:
        started = time.perf_counter()
        try:
            lowering = Lowering(model)
            engine: z3.Optimize | z3.Solver
            if optimise:
                engine = self._optimiser(lowering, model)
            else:
                engine = z3.Solver()
                engine.add(lowering.assertions)
            started = time.perf_counter()  # like the MILP back end: the solver's time, not the lowering's
            if time_limit is not None:
                engine.set(timeout=max(1, round(time_limit * 1000)))
            answer = engine.check()
            found = self._model(engine) if answer != z3.unsat else None
            if answer == z3.unknown and found is not None:
                if not lowering.satisfied_by(found):
                    found = None  # a partial assignment from an interrupted search is no plan
                elif optimise:
                    found = self._polished(lowering, model, found)
            status = status_for(answer, optimise, found is not None)
            if not status.has_plan or found is None:
                reason = engine.reason_unknown() if answer == z3.unknown else ""
                return Result(status, solve_ms=elapsed_ms(started), message=reason)
            values = lowering.values(found)
        except z3.Z3Exception as e:
            return Result(Status.ERROR, solve_ms=elapsed_ms(started), message=str(e))
        return Result(status, values, model.objective.value(values), elapsed_ms(started))

    @staticmethod
    def _optimiser(lowering: Lowering, model: Model) -> z3.Optimize:
        engine = z3.Optimize()
        engine.add(lowering.assertions)
        if model.objective.terms:
            engine.minimize(lowering.linear(model.objective))
        return engine

    @staticmethod
    def _model(engine: z3.Optimize | z3.Solver) -> z3.ModelRef | None:
        """The model Z3 holds, if any (after a limit the optimiser keeps its best one so far)."""
        try:
            return engine.model()
        except z3.Z3Exception:
            return None

    def _polished(self, lowering: Lowering, model: Model, found: z3.ModelRef) -> z3.ModelRef:
        """The best continuous values for the Booleans of an interrupted search's model.

        Its auxiliaries (``d >= |dx|``) may be loose, and the plan's objective would then exceed
        its waypoints' length; with the Booleans fixed, what is left is a linear program.
        """
        engine = self._optimiser(lowering, model)
        engine.add([b == found.eval(b, model_completion=True) for b in lowering.bools.values()])
        return engine.model() if engine.check() == z3.sat else found

    def export(self, model: Model, path: str) -> None:
        """SMT-LIB2 with the objective as ``(minimize ...)``, runnable by ``z3 FILE.smt2``."""
        if Path(path).suffix.lower() not in self.export_suffixes:
            raise InputError(f"the z3 back end exports SMT-LIB2 only: use a .smt2 file name, got '{path}'")
        text = self._optimiser(Lowering(model), model).sexpr()
        Path(path).write_text(text, encoding="utf-8")

