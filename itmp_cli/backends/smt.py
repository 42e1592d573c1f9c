"""SMT lowering to Z3: implications and clauses stay logical, so no big-M is needed.

Binaries become Booleans. A constraint over binaries only becomes a pseudo-Boolean
term, so Z3 reasons about it with its SAT core instead of through arithmetic;
a Boolean enters a mixed linear expression as ``(ite b c 0)``. Coefficients and
bounds are exact rationals (the shortest decimal of each float), so an equality
of the model holds exactly in Z3's answer.

The model is written as SMT-LIB2 text and handed to Z3 in one call: building the
same terms one by one through the Python API costs several times more than Z3's
own parser (docs/encoding.md, "The Z3 lowering").
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import z3

from ..errors import InputError
from ..model.core import Constraint, LinExpr, Literal, Model, Sense, Var, VarKind
from .base import Backend, Result, Status, Watch

_RELATION = {Sense.LE: "<=", Sense.GE: ">=", Sense.EQ: "="}
_HOLDS = {
    Sense.LE: lambda a, b: a <= b,
    Sense.GE: lambda a, b: a >= b,
    Sense.EQ: lambda a, b: a == b,
}


def _exact(value: float) -> Fraction:
    """The rational the float was written as (0.1 is 1/10, not the nearest binary fraction)."""
    return Fraction(int(value)) if float(value).is_integer() else Fraction(repr(value))


def _number(c: Fraction) -> str:
    """An SMT-LIB2 real literal of exactly ``c``."""
    if c < 0:
        return f"(- {_number(-c)})"
    if c.denominator == 1:
        return f"{c.numerator}.0"
    return f"(/ {c.numerator}.0 {c.denominator}.0)"


def _symbol_text(name: str) -> str:
    """``name`` with the characters a quoted SMT-LIB symbol cannot hold, and other control characters, as '_'."""
    return "".join("_" if c in "|\\" or ord(c) < 32 or ord(c) == 127 else c for c in name)


class Lowering:
    """The SMT-LIB2 text of a model, and one Z3 constant per variable to read the answer with."""

    def __init__(self, model: Model):
        self.model = model
        # Z3 identifies constants by name: two model variables of one name must not merge. A quoted
        # SMT-LIB symbol may hold any character but '|', '\\' and NUL (obstacle names come from the user).
        plain = {v: _symbol_text(v.name) for v in model.variables}
        repeated = {n for n, count in Counter(plain.values()).items() if count > 1}
        self.bools: dict[Var, z3.BoolRef] = {}
        self.reals: dict[Var, z3.ArithRef] = {}
        self.symbols: dict[Var, str] = {}
        lines: list[str] = []
        for v in model.variables:
            name = f"{plain[v]}#{v.index}" if plain[v] in repeated else plain[v]
            symbol = self.symbols[v] = f"|{name}|"
            if v.kind is VarKind.BINARY:
                self.bools[v] = z3.Bool(name)
                lines.append(f"(declare-const {symbol} Bool)")
            else:
                self.reals[v] = z3.Real(name)
                lo, hi = _number(_exact(v.lo)), _number(_exact(v.hi))
                lines.append(f"(declare-const {symbol} Real)")
                lines.append(
                    f"(assert (= {symbol} {lo}))" if v.lo == v.hi else f"(assert (and (<= {lo} {symbol}) (<= {symbol} {hi})))"
                )
        lines += [f"(assert {self.constraint(c)})" for c in model.constraints]
        lines += [f"(assert (=> {self.literal(i.literal)} {self.constraint(i.constraint)}))" for i in model.implications]
        lines += [f"(assert {self._clause(c.literals)})" for c in model.clauses]
        self.text = "\n".join(lines) + "\n"

    def engine(self, optimise: bool) -> z3.Optimize | z3.Solver:
        """A fresh Z3 engine holding the model: ``Optimize`` with the objective, or a plain ``Solver``."""
        if not optimise:
            solver = z3.Solver()
            solver.from_string(self.text)
            return solver
        optimiser = z3.Optimize()
        optimiser.from_string(self.text + self.objective_text())
        return optimiser

    def objective_text(self) -> str:
        return f"(minimize {self.linear(self.model.objective)})\n" if self.model.objective.terms else ""

    def literal(self, lit: Literal) -> str:
        symbol = self.symbols[lit.var]
        return symbol if lit.positive else f"(not {symbol})"

    def _clause(self, literals: tuple[Literal, ...]) -> str:
        if not literals:
            return "false"
        return self.literal(literals[0]) if len(literals) == 1 else f"(or {' '.join(self.literal(lit) for lit in literals)})"

    def _sum(self, terms: list[tuple[Var, Fraction]]) -> str:
        """``sum(c v)``; a Boolean counts as 0 or 1."""
        parts = [self._term(v, c) for v, c in terms]
        if not parts:
            return "0.0"
        return parts[0] if len(parts) == 1 else f"(+ {' '.join(parts)})"

    def _term(self, v: Var, c: Fraction) -> str:
        symbol = self.symbols[v]
        if v in self.bools:
            return f"(ite {symbol} {_number(c)} 0.0)"
        return symbol if c == 1 else f"(* {_number(c)} {symbol})"

    def linear(self, expr: LinExpr) -> str:
        terms = [(v, _exact(c)) for v, c in expr.terms]
        const = _exact(expr.const)
        return self._sum(terms) if const == 0 else f"(+ {self._sum(terms)} {_number(const)})"

    def constraint(self, con: Constraint) -> str:
        terms = [(v, _exact(c)) for v, c in con.expr.terms]
        if terms and all(v in self.bools and c.denominator == 1 for v, c in terms):
            return self._pseudo_boolean(terms, -_exact(con.expr.const), con.sense)
        return f"({_RELATION[con.sense]} {self._sum(terms)} {_number(-_exact(con.expr.const))})"

    def _pseudo_boolean(self, terms: list[tuple[Var, Fraction]], rhs: Fraction, sense: Sense) -> str:
        """``sum(c b) (sense) rhs`` over Booleans with integral c, as positive weights on literals.

        A negative ``c b`` is rewritten ``c + |c| (not b)``, which moves ``c`` to the right-hand side.
        """
        weighted: list[tuple[str, int]] = []
        for v, c in terms:
            symbol = self.symbols[v]
            if c > 0:
                weighted.append((symbol, int(c)))
            else:
                weighted.append((f"(not {symbol})", int(-c)))
                rhs -= c
        if sense is Sense.LE:
            bound = math.floor(rhs)
        elif sense is Sense.GE:
            bound = math.ceil(rhs)
        elif rhs.denominator != 1:
            return "false"
        else:
            bound = int(rhs)
        holds = _HOLDS[sense]
        if len(weighted) == 1:  # a single literal: true, false, it, or its negation
            lit, w = weighted[0]
            when_true, when_false = holds(w, bound), holds(0, bound)
            if when_true == when_false:
                return "true" if when_true else "false"
            return lit if when_true else f"(not {lit})"
        if len(weighted) == 2 and sense is Sense.EQ and weighted[0][1] == weighted[1][1] == bound:
            return f"(xor {weighted[0][0]} {weighted[1][0]})"  # exactly one: ``a = b`` once normalised
        if bound < 0 and sense is not Sense.GE:
            return "false"  # nothing weighs less than zero (Z3's pseudo-Boolean bounds are natural numbers)
        if bound <= 0 and sense is Sense.GE:
            return "true"
        kind = {Sense.LE: "pble", Sense.GE: "pbge", Sense.EQ: "pbeq"}[sense]
        weights = " ".join(str(w) for _, w in weighted)
        return f"((_ {kind} {bound} {weights}) {' '.join(lit for lit, _ in weighted)})"

    def values(self, answer: z3.ModelRef) -> dict[Var, float]:
        """Every model variable's value in ``answer``; Booleans as 0.0/1.0, reals rounded from exact rationals."""
        out: dict[Var, float] = {}
        for v, b in self.bools.items():
            out[v] = 1.0 if z3.is_true(answer.eval(b, model_completion=True)) else 0.0
        for v, x in self.reals.items():
            out[v] = float(answer.eval(x, model_completion=True).as_fraction())
        return out

    def satisfied_by(self, answer: z3.ModelRef) -> bool:
        assertions = z3.parse_smt2_string(self.text)
        return all(z3.is_true(answer.eval(a, model_completion=True)) for a in assertions)


def status_for(answer: z3.CheckSatResult, optimise: bool, has_model: bool) -> Status:
    """Z3's answer as a status: only a finished ``sat`` of the optimiser is a proven optimum.

    After a limit Z3 says ``unknown``; the optimiser may still hold the best model found so far.
    """
    if answer == z3.sat:
        return Status.OPTIMAL if optimise else Status.FEASIBLE
    if answer == z3.unsat:
        return Status.INFEASIBLE
    return Status.FEASIBLE if has_model else Status.UNKNOWN


def _value(found: z3.ModelRef, term: z3.ArithRef) -> float | None:
    """A real term's value in a model, None where Z3 gives no rational (an algebraic number)."""
    value = found.eval(term, model_completion=True)
    return float(value.as_fraction()) if isinstance(value, z3.RatNumRef) else None


@dataclass
class Engine:
    """A lowered model: its text and constants, and the Z3 engine that holds it."""

    lowering: Lowering
    engine: z3.Optimize | z3.Solver
    optimise: bool


class SmtBackend(Backend[Engine, z3.CheckSatResult]):
    """Z3: ``Optimize`` to minimise, a plain ``Solver`` when any plan will do; exact rationals, so every
    model is solved as it is."""

    name = "z3"
    export_suffixes = (".smt2",)
    failures = (z3.Z3Exception,)

    def lower(self, model: Model, optimise: bool) -> Engine:
        lowering = Lowering(model)
        return Engine(lowering, lowering.engine(optimise), optimise)

    def run(self, lowered: Engine, time_limit: float | None, watch: Watch) -> z3.CheckSatResult:
        """Z3's check; the optimiser tells ``watch`` each better plan's objective (Z3 gives no bound on
        the way), and the context's interrupt stops it as its timeout does."""
        engine = lowered.engine
        engine.set(ctrl_c=False)  # Z3 would take Ctrl-C for itself and end the check; it is the command line's
        if time_limit is not None:
            engine.set(timeout=max(1, round(time_limit * 1000)))
        if isinstance(engine, z3.Optimize) and engine.objectives():
            objective, context = engine.objectives()[0], engine.ctx  # not the engine: z3 keeps the callback while it lives

            def improved(found: z3.ModelRef) -> None:
                watch.improved(_value(found, objective))
                if watch.stopped:  # a stop that came as the check started, when an interrupt does nothing
                    context.interrupt()

            engine.set_on_model(improved)
        watch.interrupt_with(engine.ctx.interrupt)
        return z3.unknown if watch.stopped else engine.check()

    def read_back(self, lowered: Engine, answer: z3.CheckSatResult) -> Result:
        lowering, engine = lowered.lowering, lowered.engine
        found = self._model(engine) if answer != z3.unsat else None
        if answer == z3.unknown and found is not None:
            if not lowering.satisfied_by(found):
                found = None  # a partial assignment from an interrupted search is no plan
            elif lowered.optimise:
                found = self._polished(lowering, found)
        status = status_for(answer, lowered.optimise, found is not None)
        if not status.has_plan or found is None:
            return Result(status, message=engine.reason_unknown() if answer == z3.unknown else "")
        values = lowering.values(found)
        return Result(status, values, lowering.model.objective.value(values))

    @staticmethod
    def _model(engine: z3.Optimize | z3.Solver) -> z3.ModelRef | None:
        """The model Z3 holds, if any (after a limit the optimiser keeps its best one so far)."""
        try:
            return engine.model()
        except z3.Z3Exception:
            return None

    def _polished(self, lowering: Lowering, found: z3.ModelRef) -> z3.ModelRef:
        """The best continuous values for the Booleans of an interrupted search's model.

        Its auxiliaries (``d >= |dx|``) may be loose, and the plan's objective would then exceed
        its waypoints' length; with the Booleans fixed, what is left is a linear program.
        """
        engine = lowering.engine(optimise=True)
        engine.add([b == found.eval(b, model_completion=True) for b in lowering.bools.values()])
        return engine.model() if engine.check() == z3.sat else found

    def export(self, model: Model, path: str) -> None:
        """SMT-LIB2 with the objective as ``(minimize ...)``, runnable by ``z3 FILE.smt2``."""
        if Path(path).suffix.lower() not in self.export_suffixes:
            raise InputError(f"the z3 back end exports SMT-LIB2 only: use a .smt2 file name, got '{path}'")
        lowering = Lowering(model)
        Path(path).write_text(lowering.text + lowering.objective_text() + "(check-sat)\n(get-objectives)\n", encoding="utf-8")
