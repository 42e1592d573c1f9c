"""MILP lowering through PuLP: each implication gets its own big-M from the variables' bounds."""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import warnings
from collections.abc import Iterator
from pathlib import Path

import pulp

from ..errors import InputError, Terminated
from ..model.core import Constraint, LinExpr, Literal, Model, Sense, Var, VarKind
from .base import Backend, Result, Status


@contextlib.contextmanager
def _stdout_silenced() -> Iterator[None]:
    """Keep native solver banners (HiGHS prints one even when asked not to) off our stdout."""
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)


@contextlib.contextmanager
def _children_reaped(solver) -> Iterator[None]:
    """Whatever way the solve ends (an answer, Ctrl-C, SIGTERM, an error), no solver process and no
    file of PuLP's is left behind.

    PuLP runs command-line solvers (CBC) as child processes that write their model and answer files
    to the temp folder; killed mid-solve, itmp used to leave both. Here the files go to a private
    folder removed on the way out, every child PuLP starts is recorded and ended if still running,
    and SIGTERM, whose default would end itmp at once, raises ``Terminated`` for the duration so the
    cleanup runs. Only around a child's wait: an in-process solver (HiGHS) keeps the default, as a
    Python handler would run only when its native call returns.
    """
    if not isinstance(solver, pulp.LpSolver_CMD):  # in-process (HiGHS): nothing to reap
        yield
        return
    folder = tempfile.mkdtemp(prefix="itmp-solver-")
    solver.tmpDir = folder
    started: list[subprocess.Popen] = []
    plain_popen = subprocess.Popen

    class Recorded(plain_popen):  # type: ignore[misc, valid-type]
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            started.append(self)

    def terminate(signum, frame):
        raise Terminated()

    in_main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, terminate) if in_main else None
    subprocess.Popen = Recorded  # type: ignore[misc]
    try:
        yield
    finally:
        subprocess.Popen = plain_popen  # type: ignore[misc]
        for child in started:
            if child.poll() is None:
                child.kill()
                child.wait()
        if in_main:
            signal.signal(signal.SIGTERM, previous)
        shutil.rmtree(folder, ignore_errors=True)


_SENSE = {Sense.LE: pulp.LpConstraintLE, Sense.GE: pulp.LpConstraintGE, Sense.EQ: pulp.LpConstraintEQ}


def _row(terms: dict[pulp.LpVariable, float], const: float, sense: int) -> pulp.LpConstraint:
    """``Σ coef·column + const (sense) 0``, built directly: PuLP's operator overloading is slow."""
    return pulp.LpConstraint(pulp.LpAffineExpression([(v, c) for v, c in terms.items() if c != 0], constant=const), sense)


def _terms(expr: LinExpr, pv: dict[Var, pulp.LpVariable]) -> dict[pulp.LpVariable, float]:
    return {pv[v]: c for v, c in expr.terms}


class Lowering:
    """The PuLP problem for a model (without its objective when any plan will do), and the map from model
    variables to PuLP columns."""

    def __init__(self, model: Model, optimise: bool = True):
        self.model, self.optimise = model, optimise
        prob = pulp.LpProblem("itmp", pulp.LpMinimize)
        pv: dict[Var, pulp.LpVariable] = {}
        for v in model.variables:
            cat = pulp.LpBinary if v.kind is VarKind.BINARY else pulp.LpContinuous
            # The index keeps names unique after PuLP rewrites characters such as '-' in them.
            pv[v] = prob.add_variable(f"{v.name}_{v.index}", v.lo, v.hi, cat=cat)
        rows: list[pulp.LpConstraint] = []
        for c in model.constraints:
            rows.append(_row(_terms(c.expr, pv), c.expr.const, _SENSE[c.sense]))
        for imp in model.implications:
            rows.extend(self._big_m(imp.literal, imp.constraint, pv, model.global_big_m))
        for clause in model.clauses:
            if not clause.literals:  # the empty clause: an unsatisfiable row over a fixed column
                rows.append(_row({prob.add_variable("empty_clause", 0, 0): 1.0}, -1.0, pulp.LpConstraintGE))
                continue
            # Σ positive + Σ (1 - negative) >= 1
            terms: dict[pulp.LpVariable, float] = {}
            const = -1.0
            for lit in clause.literals:
                terms[pv[lit.var]] = terms.get(pv[lit.var], 0.0) + (1.0 if lit.positive else -1.0)
                const += 0.0 if lit.positive else 1.0
            rows.append(_row(terms, const, pulp.LpConstraintGE))
        for i, row in enumerate(rows):
            prob.addConstraint(row, name=f"r{i}")
        objective = _terms(model.objective, pv) if optimise else {}
        prob.setObjective(pulp.LpAffineExpression(list(objective.items()), constant=model.objective.const if optimise else 0.0))
        self.problem, self.columns = prob, pv

    @staticmethod
    def _big_m(lit: Literal, con: Constraint, pv: dict[Var, pulp.LpVariable], global_m: float | None):
        """``lit => expr (sense) 0`` as rows ``expr <= M (1 - lit)`` with the tightest M the bounds allow."""
        lo, hi = con.expr.bounds()
        if global_m is not None:
            lo, hi = min(lo, -global_m), max(hi, global_m)
        column = pv[lit.var]
        for applies, m, sense in (
            (Sense.GE is not con.sense and hi > 0, hi, pulp.LpConstraintLE),
            (Sense.LE is not con.sense and lo < 0, lo, pulp.LpConstraintGE),
        ):
            if not applies:
                continue
            # expr - M (1 - l) (sense) 0, with l = column or 1 - column
            terms = _terms(con.expr, pv)
            coef = m if lit.positive else -m
            terms[column] = terms.get(column, 0.0) + coef
            yield _row(terms, con.expr.const - (m if lit.positive else 0.0), sense)


CBC_LARGEST = 1e5
"""Largest magnitude of a number CBC may be given: it hands its answer back in a file with 8 significant
digits, which hold numbers below 10^5 to the plan's 3 decimals (docs/semantics.md, "Tolerance")."""


class MilpBackend(Backend[Lowering, None]):
    """CBC (bundled with PuLP), HiGHS (through highspy), or any other PuLP solver by its class name."""

    export_suffixes = (".lp", ".mps")
    failures = (pulp.PulpSolverError,)

    def __init__(self, solver: str):
        self.name = solver

    def _solver(self, time_limit: float | None, mip: bool = True, warm: bool = False):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if self.name == "cbc":
                # From a start, CBC's preprocessing costs more than the search it shortens (docs/encoding.md).
                options = ["preprocess off"] if warm else []
                return pulp.PULP_CBC_CMD(msg=False, timeLimit=time_limit, mip=mip, warmStart=warm, options=options)
            if self.name == "highs":
                # PuLP hands warmStart to highspy as an option it does not know: no start for HiGHS.
                # HiGHS stops at a 0.01 % gap by default; "optimal" here means proven.
                return pulp.HiGHS(msg=False, timeLimit=time_limit, mip=mip, gapRel=0.0)
            # whole seconds: some of PuLP's command-line solvers (glpsol) reject a fraction
            seconds = None if time_limit is None else math.ceil(time_limit)
            return pulp.getSolver(self.name, msg=False, timeLimit=seconds, mip=mip)

    def _run(self, prob: pulp.LpProblem, solver) -> None:
        with warnings.catch_warnings(), _children_reaped(solver):
            warnings.simplefilter("ignore")
            with _stdout_silenced():
                prob.solve(solver)

    def lower(self, model: Model, optimise: bool) -> Lowering:
        """The PuLP problem (big-M rows from the bounds are exact for every model), the start as initial values."""
        largest = max((max(-v.lo, v.hi) for v in model.variables), default=0.0)
        if self.name == "cbc" and largest > CBC_LARGEST:
            raise InputError(
                f"CBC returns its answer to 8 significant digits, too few for this model's numbers (up to {largest:g}; "
                f"at most {CBC_LARGEST:g}): use --solver highs or auto, or give the world in larger units"
            )
        lowering = Lowering(model, optimise)
        if model.start is not None:
            for v, value in model.start.items():
                lowering.columns[v].setInitialValue(value)
        return lowering

    def run(self, lowered: Lowering, time_limit: float | None) -> None:
        """PuLP keeps the answer on the problem itself."""
        self._run(lowered.problem, self._solver(time_limit, warm=lowered.model.start is not None))

    def read_back(self, lowered: Lowering, answer: None) -> Result:
        status = _status(lowered.problem)
        if not status.has_plan:
            return Result(status)
        if not lowered.optimise:
            status = Status.FEASIBLE
        values = self._polished(lowered)
        return Result(status, values, lowered.model.objective.value(values))

    def _polished(self, lowering: Lowering) -> dict[Var, float]:
        """Fix the binaries at their rounded values and re-solve the LP.

        A binary the solver reports as 0.999999 lets a big-M row slip by M·1e-6;
        the LP with the discrete choices fixed gives the continuous values exactly.
        """
        pv, model = lowering.columns, lowering.model
        raw = {v: (pv[v].varValue or 0.0) for v in model.variables}
        if all(abs(raw[v] - round(raw[v])) <= 1e-9 for v in model.binaries):
            return raw  # integral already: no row can slip, and re-solving could only move ties
        for v in model.binaries:
            r = float(round(raw[v]))
            pv[v].lowBound = pv[v].upBound = r
        self._run(lowering.problem, self._solver(None, mip=False))
        if lowering.problem.status != pulp.LpStatusOptimal:
            return {v: (float(round(raw[v])) if v.kind is VarKind.BINARY else raw[v]) for v in model.variables}
        return {v: (pv[v].varValue or 0.0) for v in model.variables}

    def export(self, model: Model, path: str) -> None:
        prob = Lowering(model).problem
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if Path(path).suffix.lower() == ".mps":
                prob.writeMPS(path)
            else:
                prob.writeLP(path)


def _status(prob: pulp.LpProblem) -> Status:
    """PuLP says 'Optimal' also after a time limit with an incumbent; sol_status tells them apart."""
    sol = getattr(prob, "sol_status", None)
    if sol == pulp.LpSolutionOptimal:
        return Status.OPTIMAL
    if sol == pulp.LpSolutionIntegerFeasible:
        return Status.FEASIBLE
    if sol == pulp.LpSolutionInfeasible or prob.status == pulp.LpStatusInfeasible:
        return Status.INFEASIBLE
    if sol == pulp.LpSolutionUnbounded or prob.status == pulp.LpStatusUnbounded:
        return Status.ERROR  # every variable is bounded, so this is a solver fault
    if prob.status == pulp.LpStatusOptimal:
        return Status.OPTIMAL
    return Status.UNKNOWN
