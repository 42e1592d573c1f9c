"""A small solver-neutral optimisation model.

Variables carry bounds; constraints are linear. Logical structure is kept as two
kinds of statement instead of being linearised here:

* ``Implication(literal, constraint)``: when the literal is true the constraint holds;
* ``Clause(literals)``: at least one literal is true.

Each back end lowers these its own way: the MILP one with a big-M derived from
the variables' bounds for every single implication, the SMT one natively.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field


class VarKind(enum.Enum):
    CONTINUOUS = "continuous"
    BINARY = "binary"


@dataclass(frozen=True, eq=False)
class Var:
    """A decision variable; identity is the object, the index orders them for output."""

    index: int
    name: str
    lo: float
    hi: float
    kind: VarKind

    def __repr__(self) -> str:
        return self.name

    def __add__(self, other: Var | float | LinExpr) -> LinExpr:
        return LinExpr.of(self) + other

    def __sub__(self, other: Var | float | LinExpr) -> LinExpr:
        return LinExpr.of(self) - other

    def __neg__(self) -> LinExpr:
        return -LinExpr.of(self)

    def __mul__(self, factor: float) -> LinExpr:
        return LinExpr.of(self) * factor

    __rmul__ = __mul__


@dataclass(frozen=True)
class Literal:
    """A binary variable, or its negation."""

    var: Var
    positive: bool = True

    def __invert__(self) -> Literal:
        return Literal(self.var, not self.positive)

    def value(self, values: Mapping[Var, float]) -> bool:
        return (values[self.var] > 0.5) == self.positive


@dataclass(frozen=True)
class LinExpr:
    """``sum(coef * var) + const``; immutable, so expressions can be shared freely."""

    terms: tuple[tuple[Var, float], ...] = ()
    const: float = 0.0

    @staticmethod
    def build(terms: Iterable[tuple[Var, float]], const: float = 0.0) -> LinExpr:
        merged: dict[Var, float] = {}
        for v, c in terms:
            merged[v] = merged.get(v, 0.0) + c
        return LinExpr(tuple(sorted(((v, c) for v, c in merged.items() if c != 0), key=lambda t: t[0].index)), const)

    @staticmethod
    def of(value: Var | float | LinExpr) -> LinExpr:
        if isinstance(value, LinExpr):
            return value
        if isinstance(value, Var):
            return LinExpr(((value, 1.0),))
        return LinExpr((), float(value))

    def __add__(self, other: Var | float | LinExpr) -> LinExpr:
        o = LinExpr.of(other)
        return LinExpr.build(self.terms + o.terms, self.const + o.const)

    __radd__ = __add__

    def __neg__(self) -> LinExpr:
        return LinExpr(tuple((v, -c) for v, c in self.terms), -self.const)

    def __sub__(self, other: Var | float | LinExpr) -> LinExpr:
        return self + (-LinExpr.of(other))

    def __rsub__(self, other: Var | float | LinExpr) -> LinExpr:
        return LinExpr.of(other) - self

    def __mul__(self, factor: float) -> LinExpr:
        return LinExpr(tuple((v, c * factor) for v, c in self.terms if c * factor != 0), self.const * factor)

    __rmul__ = __mul__

    def bounds(self) -> tuple[float, float]:
        """Interval of values the expression can take within the variables' bounds."""
        lo = hi = self.const
        for v, c in self.terms:
            a, b = c * v.lo, c * v.hi
            lo += min(a, b)
            hi += max(a, b)
        return lo, hi

    def value(self, values: Mapping[Var, float]) -> float:
        return self.const + sum(c * values[v] for v, c in self.terms)


class Sense(enum.Enum):
    LE = "<="
    GE = ">="
    EQ = "=="


@dataclass(frozen=True)
class Constraint:
    """``expr (sense) 0``."""

    expr: LinExpr
    sense: Sense

    def always_true(self) -> bool:
        lo, hi = self.expr.bounds()
        return {Sense.LE: hi <= 0, Sense.GE: lo >= 0, Sense.EQ: lo == hi == 0}[self.sense]

    def holds(self, values: Mapping[Var, float], tolerance: float = 1e-7) -> bool:
        v = self.expr.value(values)
        return {Sense.LE: v <= tolerance, Sense.GE: v >= -tolerance, Sense.EQ: abs(v) <= tolerance}[self.sense]

    def never_true(self) -> bool:
        lo, hi = self.expr.bounds()
        return {Sense.LE: lo > 0, Sense.GE: hi < 0, Sense.EQ: lo > 0 or hi < 0}[self.sense]


def le(a: Var | float | LinExpr, b: Var | float | LinExpr) -> Constraint:
    return Constraint(LinExpr.of(a) - LinExpr.of(b), Sense.LE)


def ge(a: Var | float | LinExpr, b: Var | float | LinExpr) -> Constraint:
    return Constraint(LinExpr.of(a) - LinExpr.of(b), Sense.GE)


def eq(a: Var | float | LinExpr, b: Var | float | LinExpr) -> Constraint:
    return Constraint(LinExpr.of(a) - LinExpr.of(b), Sense.EQ)


@dataclass(frozen=True)
class Implication:
    literal: Literal
    constraint: Constraint


@dataclass(frozen=True)
class Clause:
    literals: tuple[Literal, ...]


@dataclass
class Model:
    """Variables, linear constraints, implications, clauses and a linear objective to minimise."""

    variables: list[Var] = field(default_factory=list)
    constraints: list[Constraint] = field(default_factory=list)
    implications: list[Implication] = field(default_factory=list)
    clauses: list[Clause] = field(default_factory=list)
    objective: LinExpr = field(default_factory=LinExpr)
    start: dict[Var, float] | None = None
    """A full assignment a back end may use as a warm start (e.g. from a geometric first plan)."""
    global_big_m: float | None = None
    """When set, a MILP lowering uses this one constant for every implication, as the slides do,
    instead of the tightest M each one's bounds allow (kept to measure what that costs)."""
    grid_exact: bool = False
    """The builder's claim that, for every assignment of the binaries, the continuous part has an
    optimal point on any grid that holds every number of the model (docs/encoding.md, "Why a grid is
    exact"): a back end on integers (CP-SAT) may then scale instead of approximating. False claims
    nothing; a generic model makes no claim."""

    def var(self, name: str, lo: float, hi: float) -> Var:
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
            raise ValueError(f"variable {name} needs finite bounds lo <= hi, got [{lo}, {hi}]")
        v = Var(len(self.variables), name, float(lo), float(hi), VarKind.CONTINUOUS)
        self.variables.append(v)
        return v

    def binary(self, name: str) -> Var:
        v = Var(len(self.variables), name, 0.0, 1.0, VarKind.BINARY)
        self.variables.append(v)
        return v

    def add(self, constraint: Constraint) -> None:
        if not constraint.always_true():
            self.constraints.append(constraint)

    def implies(self, literal: Literal, constraint: Constraint) -> None:
        if constraint.always_true():
            return
        if constraint.never_true():
            self.clauses.append(Clause((~literal,)))
            return
        self.implications.append(Implication(literal, constraint))

    def clause(self, literals: Iterable[Literal]) -> None:
        self.clauses.append(Clause(tuple(literals)))

    def minimise(self, objective: LinExpr) -> None:
        self.objective = objective

    def satisfied_by(self, values: Mapping[Var, float]) -> bool:
        """Whether an assignment meets every bound, constraint, implication and clause."""
        return (
            all(v.lo - 1e-7 <= values[v] <= v.hi + 1e-7 for v in self.variables)
            and all(c.holds(values) for c in self.constraints)
            and all(c.constraint.holds(values) for c in self.implications if c.literal.value(values))
            and all(any(lit.value(values) for lit in c.literals) for c in self.clauses)
        )

    @property
    def binaries(self) -> list[Var]:
        return [v for v in self.variables if v.kind is VarKind.BINARY]

    def size(self) -> dict[str, int]:
        """Counts for reports: variables, binaries, and rows (constraints + implications + clauses)."""
        return {
            "variables": len(self.variables),
            "binaries": len(self.binaries),
            "constraints": len(self.constraints) + len(self.implications) + len(self.clauses),
        }
