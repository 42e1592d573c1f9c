"""CP-SAT lowering through OR-Tools: implications as enforcement literals, continuous variables on an integer grid.

CP-SAT solves over integers only. A continuous variable ``x`` becomes an integer ``X`` with
``x = X / S`` for one scale ``S = 10^s`` per model, and every row is multiplied into integers.
That is exact only when the model's optimum lies on the grid: the builder says so with
``Model.grid_exact`` (the encoder's rows are a network system once the binaries are fixed, whose
optimum lies on any grid holding all the model's numbers). When it does not, or no scale up to
``10^MAX_EXPONENT`` holds every number, or the integers would grow past ``INT_LIMIT``, the back end
declines with a one-sentence reason rather than approximate: ``decline_reason`` tells a caller
beforehand, and ``solve`` returns ``Status.ERROR`` with the same reason.

The integer form (``Grid``) is plain Python, so asking ``decline_reason`` does not import OR-Tools.
"""

from __future__ import annotations

import errno
import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError
from ..model.core import Constraint, LinExpr, Literal, Model, Sense, Var, VarKind
from .base import Backend, Result, Status, Watch

if TYPE_CHECKING:
    from ortools.sat.python import cp_model

MAX_EXPONENT = 6
"""Largest power of ten for the grid scale ``S`` and for a row's own multiplier ``r``: 10^6."""
INT_LIMIT = 2**53
"""Bound on every scaled bound and on every row's largest activity ``Σ |a_i| max|X_i| + |rhs|``: far below
CP-SAT's int64 overflow check, and every such integer is still exact as a float (objective, read back)."""
REL_TOL = 1e-12
"""How close a float must be to a decimal to count as it: absorbs the noise of float arithmetic (``0.1 * 3``
is off by 4e-17), no more. A looser tolerance once took 1234.567891 for 1234.56789 (relative 8e-10) and
put the model on a grid one digit too coarse."""
SEED = 0
WORKERS = 1
"""One worker and a fixed seed: the same model gives the same plan on every run (see CpSatBackend)."""


@functools.lru_cache(maxsize=4096)
def _decimal(value: float) -> tuple[int, int] | None:
    """``(n, k)`` with ``value == n / 10^k`` (within REL_TOL) for the least ``k <= MAX_EXPONENT``; None if none."""
    for k in range(MAX_EXPONENT + 1):
        n = round(value * 10**k)
        if math.isclose(value, n / 10**k, rel_tol=REL_TOL, abs_tol=REL_TOL):
            return n, k
    return None


class Decline(Exception):
    """The model has no exact integer form; the message is the plain reason."""


def _names(terms: tuple[tuple[Var, float], ...]) -> str:
    shown = ", ".join(v.name for v, _ in terms[:3])
    return shown + (", ..." if len(terms) > 3 else "")


def _number(value: float, where: str) -> tuple[int, int]:
    found = _decimal(value)
    if found is None:
        raise Decline(
            f"{where} holds {value!r}, which is no decimal of at most {MAX_EXPONENT} places, so no integer grid holds it"
        )
    return found


@dataclass
class _Row:
    """A row before the scale is chosen: ``Σ cont + S·(Σ bins + const) (sense) 0``, all as decimals;
    the constant of a wide row (more than two continuous variables) stays a float, rounded later."""

    continuous: list[tuple[Var, tuple[int, int]]]
    binary: list[tuple[Var, tuple[int, int]]]
    const: tuple[int, int] | float
    sense: Sense
    literal: Literal | None
    where: str


def _wide(row: _Row) -> bool:
    """A row over more than two continuous variables: no network row, so no position the grid must hold."""
    return isinstance(row.const, float)


@dataclass
class IntRow:
    """``lo <= Σ coeffs·vars <= hi`` over the integer variables (None: unbounded), enforced by ``literal``."""

    variables: list[Var]
    coeffs: list[int]
    lo: int | None
    hi: int | None
    literal: Literal | None


class Grid:
    """The integer form of a model: the scale ``S``, integer bounds, integral rows and objective.

    A row's continuous coefficients are first divided by their smallest magnitude, so that a
    network row reads ``x_i - x_j + Σ b_j z_j + c (sense) 0`` whatever multiple the builder wrote:
    its numbers ``b_j`` and ``c`` are then positions, which the grid must hold (``S b_j``, ``S c``
    integral). The continuous coefficients are ratios: the row's own multiplier ``r`` makes them
    integral. A row over binaries only needs no grid, only its ``r``. The objective needs no grid
    either: any positive multiple has the same minimisers, so it is ``S r_obj`` times the model's.
    """

    def __init__(self, model: Model, optimise: bool = True):
        movable = [v for v in model.variables if v.kind is VarKind.CONTINUOUS and v.lo < v.hi]
        if movable and not model.grid_exact:
            raise Decline(
                "the model does not claim that an integer grid holds its optimum (a relation over several coordinates, "
                "a slanted polygon edge, or Euclidean length cuts), and CP-SAT solves over integers only"
            )
        self.model = model
        exponent = 0
        bounds: dict[Var, tuple[tuple[int, int], tuple[int, int]]] = {}
        for v in model.variables:
            if v.kind is VarKind.CONTINUOUS:
                where = f"the bounds of {v.name}"
                bounds[v] = (_number(v.lo, where), _number(v.hi, where))
                exponent = max(exponent, bounds[v][0][1], bounds[v][1][1])
        pending: list[_Row] = []
        self.false_literals: list[Literal | None] = []
        """Rows without terms that fail: the enforcing literal must be false (None: the model is infeasible)."""
        for literal, con in [(None, c) for c in model.constraints] + [(i.literal, i.constraint) for i in model.implications]:
            row = self._decimals(con, literal)
            if row is None:
                continue
            if row.continuous:
                exponent = max([exponent] + [d[1] for _, d in row.binary])
                if not _wide(row):
                    exponent = max(exponent, row.const[1])
            pending.append(row)
        self.exponent = exponent
        self.scale = 10**exponent
        self.bounds = {v: (self._at_scale(lo), self._at_scale(hi)) for v, (lo, hi) in bounds.items()}
        for v, (lo, hi) in self.bounds.items():
            if max(abs(lo), abs(hi)) > INT_LIMIT:
                raise Decline(f"the bounds of {v.name} at a grid of 1/{self.scale} exceed 2^53, too large for exact integers")
        self.rows = [self._integral(row) for row in pending]
        self.objective = self._objective(model.objective) if optimise else None

    def _at_scale(self, d: tuple[int, int]) -> int:
        return d[0] * 10 ** (self.exponent - d[1])

    def _decimals(self, con: Constraint, literal: Literal | None) -> _Row | None:
        """The row's numbers as decimals, continuous coefficients divided by their smallest magnitude."""
        expr = con.expr
        terms = [(v, c) for v, c in expr.terms if c != 0]
        if not terms:  # nothing to scale: decide it now
            holds = {Sense.LE: expr.const <= 0, Sense.GE: expr.const >= 0, Sense.EQ: expr.const == 0}[con.sense]
            if not holds:
                self.false_literals.append(literal)
            return None
        where = f"a row over {_names(expr.terms)}"
        magnitudes = [abs(c) for v, c in terms if v.kind is VarKind.CONTINUOUS]
        a = min(magnitudes) if magnitudes else 1.0
        continuous, binary = [], []
        for v, c in terms:
            (continuous if v.kind is VarKind.CONTINUOUS else binary).append((v, _number(c if a == 1.0 else c / a, where)))
        const = expr.const if a == 1.0 else expr.const / a
        wide = sum(1 for v, _ in terms if v.kind is VarKind.CONTINUOUS) > 2
        return _Row(continuous, binary, const if wide else _number(const, where), con.sense, literal, where)

    def _integral(self, row: _Row) -> IntRow:
        """``r·S·row`` in integers: continuous coefficients times ``r``, the rest times ``r·S`` (binaries only: ``r``)."""
        s = self.exponent if row.continuous else 0
        r = max([d[1] for _, d in row.continuous], default=0)
        if not row.continuous:
            r = max([row.const[1]] + [d[1] for _, d in row.binary])
        variables = [v for v, _ in row.continuous] + [v for v, _ in row.binary]
        coeffs = [n * 10 ** (r - k) for _, (n, k) in row.continuous] + [n * 10 ** (r + s - k) for _, (n, k) in row.binary]
        if _wide(row):
            lo, hi = self._rounded_bounds(row, r)
        else:
            rhs = -row.const[0] * 10 ** (r + s - row.const[1])
            lo = None if row.sense is Sense.LE else rhs
            hi = None if row.sense is Sense.GE else rhs
        self._check_size(variables, coeffs, 0 if lo is None and hi is None else max(abs(lo or 0), abs(hi or 0)), row.where)
        return IntRow(variables, coeffs, lo, hi, row.literal)

    def _rounded_bounds(self, row: _Row, r: int) -> tuple[int | None, int | None]:
        """A wide row's right-hand side, rounded to the grid in the direction that keeps every grid point.

        With integral continuous coefficients (r = 0) and binary coefficients on the grid, the
        left-hand side takes only grid values at grid points, so ``lhs <= c`` holds there exactly
        when ``lhs <= floor(c)`` does (and ``>=`` with the ceiling): the rounding changes no solution.
        Such rows are the Manhattan auxiliaries' and the planner's cuts on the objective (a bound, a
        cutoff, a held criterion), whose constants would otherwise force a finer grid on everything.
        """
        if r != 0:
            raise Decline(
                f"{row.where} has fractional ratios between its continuous coefficients; no grid holds its values exactly"
            )
        exact = -row.const * self.scale
        nearest = round(exact)
        on_grid = math.isclose(exact, nearest, rel_tol=REL_TOL, abs_tol=REL_TOL)
        lo = hi = None
        if row.sense is not Sense.LE:
            lo = nearest if on_grid else math.ceil(exact)
        if row.sense is not Sense.GE:
            hi = nearest if on_grid else math.floor(exact)
        if lo is not None and hi is not None and lo > hi:  # an equality off the grid: no grid point meets it
            self.false_literals.append(row.literal)
            return 0, 0
        return lo, hi

    def _objective(self, objective: LinExpr) -> IntRow:
        """``r_obj·S·objective`` without its constant, with the least ``r_obj`` that makes it integral."""
        terms = [(v, c) for v, c in objective.terms if c != 0]
        decimals = [(v, _number(c, f"the objective's coefficient of {v.name}")) for v, c in terms]
        shifts = [d[1] if v.kind is VarKind.CONTINUOUS else d[1] - self.exponent for v, d in decimals]
        r = max([0, *shifts])
        coeffs = [n * 10 ** (r - k + (0 if v.kind is VarKind.CONTINUOUS else self.exponent)) for v, (n, k) in decimals]
        variables = [v for v, _ in decimals]
        self._check_size(variables, coeffs, 0, "the objective")
        self.objective_multiplier = 10**r * self.scale
        """The integer objective is this multiple of the model's (constant left out)."""
        return IntRow(variables, coeffs, None, None, None)

    def _check_size(self, variables: list[Var], coeffs: list[int], rhs: int, where: str) -> None:
        largest = abs(rhs) + sum(
            abs(c) * (max(map(abs, self.bounds[v])) if v in self.bounds else 1) for v, c in zip(variables, coeffs)
        )
        if largest > INT_LIMIT:
            raise Decline(f"{where} at a grid of 1/{self.scale} reaches values beyond 2^53, too large for exact integers")

    def value(self, v: Var, x: int) -> float:
        """A solution's integer back in model units: ``X / S`` (Python's int division is correctly rounded)."""
        return x / self.scale if v.kind is VarKind.CONTINUOUS else float(x)


class Lowering:
    """The CpModel of a model's integer form, and one CP-SAT variable per model variable (in model order)."""

    def __init__(self, grid: Grid):
        from ortools.sat.python import cp_model

        self.grid = grid
        cp = self.cp = cp_model.CpModel()
        self.columns: dict[Var, cp_model.IntVar] = {}
        for v in grid.model.variables:
            if v.kind is VarKind.BINARY:
                self.columns[v] = cp.new_bool_var(v.name)
            else:
                self.columns[v] = cp.new_int_var(*grid.bounds[v], v.name)
        for row in grid.rows:
            expr = cp_model.LinearExpr.weighted_sum([self.columns[v] for v in row.variables], row.coeffs)
            lo = cp_model.INT_MIN if row.lo is None else row.lo
            hi = cp_model.INT_MAX if row.hi is None else row.hi
            ct = cp.add_linear_constraint(expr, lo, hi)
            if row.literal is not None:
                ct.only_enforce_if(self.literal(row.literal))
        for clause in grid.model.clauses:  # the empty clause is CP-SAT's false constraint: the model is infeasible
            cp.add_bool_or([self.literal(lit) for lit in clause.literals])
        for literal in grid.false_literals:
            cp.add_bool_or([] if literal is None else [~self.literal(literal)])
        if grid.objective is not None:
            cp.minimize(
                cp_model.LinearExpr.weighted_sum([self.columns[v] for v in grid.objective.variables], grid.objective.coeffs)
            )
            # CP-SAT reports, and an exported model states, the objective in the model's units.
            multiplier = grid.objective_multiplier
            cp.proto.objective.scaling_factor = 1.0 / multiplier
            cp.proto.objective.offset = grid.model.objective.const * multiplier
        if grid.model.start is not None:
            self._hint(grid.model.start)

    def literal(self, lit: Literal) -> cp_model.LiteralT:
        column = self.columns[lit.var]
        return column if lit.positive else ~column

    def _hint(self, start: dict[Var, float]) -> None:
        """Every variable of the start, continuous ones rounded to the grid and clamped to their bounds."""
        for v, value in start.items():
            column = self.columns.get(v)
            if column is None:
                continue
            if v.kind is VarKind.BINARY:
                self.cp.add_hint(column, value > 0.5)
            else:
                lo, hi = self.grid.bounds[v]
                self.cp.add_hint(column, min(max(round(value * self.grid.scale), lo), hi))


def decline_reason(model: Model, *, optimise: bool = True) -> str | None:
    """Why CP-SAT cannot solve ``model`` exactly, in one sentence; None when it can (OR-Tools not needed)."""
    try:
        Grid(model, optimise)
    except Decline as e:
        return str(e)
    return None


class CpSatBackend(Backend[Lowering, tuple["cp_model.CpSolver", "cp_model.CpSolverStatus"]]):
    """OR-Tools CP-SAT on the model's integer form; declines models no integer grid holds exactly.

    Runs with one worker and a fixed seed, so a model's answer is the same on every run (without a
    time limit: a limit stops the search at a wall-clock moment). Two workers run a parallel portfolio
    that returned different optimal plans on repeated runs of pickdrop-3, and were no faster on the
    pickdrop-2..4 models on two cores, so one it is.
    """

    name = "cpsat"
    export_suffixes = (".pb", ".pbtxt")
    """Binary or text protocol buffer (CpModelProto). One-dot suffixes, so ``Path(name).suffix`` tells them apart."""
    failures = (Decline,)

    def __init__(self) -> None:
        # Like the other back ends, the solver's library is loaded with the back end (cp_model brings
        # pandas and numpy: about 0.3 s), not inside the first solve's clock.
        import ortools.sat.python.cp_model  # noqa: F401

    def decline_reason(self, model: Model, *, optimise: bool = True) -> str | None:
        return decline_reason(model, optimise=optimise)

    def lower(self, model: Model, optimise: bool) -> Lowering:
        """The CpModel, or ``Decline`` with the reason ``decline_reason`` gives."""
        return Lowering(Grid(model, optimise))

    def run(self, lowered: Lowering, time_limit: float | None, watch: Watch) -> tuple[cp_model.CpSolver, cp_model.CpSolverStatus]:
        """CP-SAT's solve, its plans and bounds told to ``watch`` (in model units: the objective's scaling
        factor sees to it), stopped by ``stop_search`` when the watch is stopped."""
        from ortools.sat.python import cp_model

        class Reporter(cp_model.CpSolverSolutionCallback):
            def on_solution_callback(self) -> None:
                if lowered.grid.objective is not None:
                    watch.improved(self.objective_value, self.best_objective_bound)
                if watch.stopped:  # a stop that came as the search started, before it could be stopped
                    self.stop_search()

        def bound(value: float) -> None:
            watch.improved(bound=value)
            if watch.stopped:
                solver.stop_search()

        solver = cp_model.CpSolver()
        solver.parameters.num_workers = WORKERS
        solver.parameters.random_seed = SEED
        solver.parameters.log_search_progress = False
        solver.parameters.catch_sigint_signal = False  # Ctrl-C is the command line's (and CP-SAT's own handler crashed)
        if time_limit is not None:
            solver.parameters.max_time_in_seconds = max(0.0, time_limit)
        if lowered.grid.objective is not None:
            solver.best_bound_callback = bound
        watch.interrupt_with(solver.stop_search)  # a no-op until the search has started: the callbacks look again
        if watch.stopped:
            solver.parameters.max_time_in_seconds = 0.0
        return solver, solver.solve(lowered.cp, Reporter())

    def read_back(self, lowered: Lowering, answer: tuple[cp_model.CpSolver, cp_model.CpSolverStatus]) -> Result:
        """CP-SAT's status and solution in model terms; the answer is checked against the model itself."""
        from ortools.sat.python import cp_model

        solver, status = answer
        if status == cp_model.INFEASIBLE:
            return Result(Status.INFEASIBLE)
        if status == cp_model.MODEL_INVALID:
            return Result(Status.ERROR, message=f"CP-SAT rejected the lowered model: {lowered.cp.validate() or 'no details'}")
        if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            limit = solver.parameters.max_time_in_seconds
            why = f"the time limit of {limit:g} s" if math.isfinite(limit) else solver.solution_info() or "no details"
            return Result(Status.UNKNOWN, message=f"CP-SAT stopped without a plan ({why})")
        grid, model = lowered.grid, lowered.grid.model
        solution = solver.response_proto.solution
        values = {v: grid.value(v, solution[column.index]) for v, column in lowered.columns.items()}
        if not model.satisfied_by(values):  # a number rounded to the grid within REL_TOL moved a binding row
            return Result(Status.ERROR, message="CP-SAT's answer, scaled back from the grid, misses a row of the model")
        proven = status == cp_model.OPTIMAL and grid.objective is not None  # an objective: optimality was asked for
        return Result(Status.OPTIMAL if proven else Status.FEASIBLE, values, model.objective.value(values))

    def export(self, model: Model, path: str) -> None:
        """CpModelProto as text (``.pbtxt``) or binary (``.pb``), readable by CP-SAT and protobuf.

        CP-SAT's own ``export_to_file`` picks text for a name ending in ``txt`` (case-sensitive), binary
        otherwise; the text is written here so that ``M.PBTXT`` is text too.
        """
        suffix = Path(path).suffix.lower()
        if suffix not in self.export_suffixes:
            raise InputError(
                f"the cpsat back end exports a CpModelProto: use a .pbtxt (text) or .pb (binary) file name, got '{path}'"
            )
        try:
            lowering = self.lower(model, optimise=True)
        except Decline as e:
            raise InputError(f"cpsat cannot export this model: {e}") from None
        if suffix == ".pbtxt":
            Path(path).write_text(str(lowering.cp.proto), encoding="utf-8")
        elif not lowering.cp.export_to_file(str(path)):
            raise OSError(errno.EIO, "CP-SAT could not write the file", str(path))
