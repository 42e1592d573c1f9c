"""MILP lowering through PuLP: each implication gets its own big-M from the variables' bounds."""

from __future__ import annotations

import contextlib
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import warnings
from collections.abc import Iterator
from pathlib import Path

import pulp

from ..errors import InputError
from ..model.core import Constraint, LinExpr, Literal, Model, Sense, Var, VarKind
from .base import Backend, Result, Status, Watch, watched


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
def _children_reaped(solver, watch: Watch) -> Iterator[None]:
    """Whatever way the solve ends (an answer, a stop, an abort, an error), no solver process and no
    file of PuLP's is left behind.

    PuLP runs command-line solvers (CBC) as child processes that write their model and answer files
    to the temp folder; killed mid-solve, itmp used to leave both. Here the files go to a private
    folder removed on the way out, and every child PuLP starts is recorded and ended if still running.
    ``watch.stop`` sends the children SIGINT, on which CBC ends its search and writes the best plan it
    has, as at its time limit; ``watch.abort`` kills them. CBC's log goes to the folder too, and
    ``watch.poll`` reads its plans and bounds from it (CBC has no callbacks).
    """
    if not isinstance(solver, pulp.LpSolver_CMD):  # in-process (HiGHS): nothing to reap
        yield
        return
    folder = tempfile.mkdtemp(prefix="itmp-solver-")
    solver.tmpDir = folder
    started: list[subprocess.Popen] = []
    plain_popen = subprocess.Popen
    aborted = False

    class Recorded(plain_popen):  # type: ignore[misc, valid-type]
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            started.append(self)
            if watch.stopped:  # the stop came while PuLP wrote the model
                self.send_signal(signal.SIGKILL if aborted else signal.SIGINT)

    def interrupt() -> None:
        for child in list(started):
            if child.poll() is None:
                child.send_signal(signal.SIGINT)

    def kill() -> None:
        """Called from the waiting thread, which may not wait for this one (base.watched): the files go now."""
        nonlocal aborted
        aborted = True
        for child in list(started):
            if child.poll() is None:
                child.kill()
        shutil.rmtree(folder, ignore_errors=True)

    if isinstance(solver, pulp.COIN_CMD):
        log = solver.optionsDict["logPath"] = os.path.join(folder, "cbc.log")
        watch.poll = CbcLog(log, watch).read
    watch.interrupt_with(interrupt, kill)
    subprocess.Popen = Recorded  # type: ignore[misc]
    try:
        yield
    finally:
        subprocess.Popen = plain_popen  # type: ignore[misc]
        for child in started:
            if child.poll() is None:
                child.kill()
                child.wait()
        shutil.rmtree(folder, ignore_errors=True)


class CbcLog:
    """The plans and bounds in CBC's log, as it writes them (a solution of CBC's, the bound after the
    root's cuts, the line every so many nodes), told to ``watch``."""

    INCUMBENT = re.compile(r"(?:Integer solution of|solution with cost) (\S+)|(\S+) best solution, best possible (\S+)")
    BOUND = re.compile(r"(?:Continuous objective value is|changed objective from \S+ to) (\S+)")

    def __init__(self, path: str, watch: Watch):
        self.path, self.watch, self.offset = path, watch, 0

    def read(self) -> None:
        try:
            with open(self.path, encoding="utf-8", errors="replace") as f:
                f.seek(self.offset)
                text = f.read()
        except OSError:
            return
        complete = text.rfind("\n") + 1  # a line CBC is still writing waits for the next read
        self.offset += len(text[:complete].encode("utf-8"))
        for line in text[:complete].splitlines():
            with contextlib.suppress(ValueError):
                if found := self.INCUMBENT.search(line):
                    incumbent, best, bound = found.groups()
                    self.watch.improved(float(incumbent or best), None if bound is None else float(bound))
                elif found := self.BOUND.search(line):
                    self.watch.improved(bound=float(found.group(1)))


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


class WatchedHiGHS(pulp.HiGHS):
    """PuLP's HiGHS telling ``watch`` of each better plan and of the bound (HiGHS's MIP callbacks), and
    stopped by it through HiGHS's user interrupt."""

    def __init__(self, watch: Watch, **options):
        super().__init__(**options)
        self.watch = watch

    def callSolver(self, lp: pulp.LpProblem) -> None:
        highs = lp.solverModel
        highs.HandleUserInterrupt = True  # asked at every interrupt callback (simplex, IPM, MIP)
        highs.cbMipImprovingSolution += lambda event: self.watch.improved(event.data_out.objective_function_value)
        highs.cbMipInterrupt += lambda event: self.watch.improved(bound=event.data_out.mip_dual_bound)
        self.watch.interrupt_with(highs.cancelSolve)
        super().callSolver(lp)

    def findSolutionValues(self, lp: pulp.LpProblem):
        """PuLP takes every interrupted HiGHS for one with a plan: only one with a feasible solution is."""
        import highspy

        highs = lp.solverModel
        if highs.getModelStatus() == highspy.HighsModelStatus.kInterrupt and highs.getInfo().primal_solution_status != 2:
            return pulp.LpStatusNotSolved, pulp.LpSolutionNoSolutionFound  # 2: kSolutionStatusFeasible
        return super().findSolutionValues(lp)


class MilpBackend(Backend[Lowering, bool]):
    """CBC (bundled with PuLP), HiGHS (through highspy), or any other PuLP solver by its class name."""

    export_suffixes = (".lp", ".mps")
    failures = (pulp.PulpSolverError,)

    def __init__(self, solver: str):
        self.name = solver

    def _solver(self, time_limit: float | None, watch: Watch, mip: bool = True, warm: bool = False):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if self.name == "cbc":
                # From a start, CBC's preprocessing costs more than the search it shortens (docs/encoding.md).
                options = ["preprocess off"] if warm else []
                return pulp.PULP_CBC_CMD(msg=False, timeLimit=time_limit, mip=mip, warmStart=warm, options=options)
            if self.name == "highs":
                # PuLP hands warmStart to highspy as an option it does not know: no start for HiGHS.
                # HiGHS stops at a 0.01 % gap by default; "optimal" here means proven.
                return WatchedHiGHS(watch, msg=False, timeLimit=time_limit, mip=mip, gapRel=0.0)
            # whole seconds: some of PuLP's command-line solvers (glpsol) reject a fraction
            seconds = None if time_limit is None else math.ceil(time_limit)
            return pulp.getSolver(self.name, msg=False, timeLimit=seconds, mip=mip)

    def _run(self, prob: pulp.LpProblem, solver, watch: Watch) -> bool:
        """Whether the solver answered: one stopped before it could (CBC given SIGINT while it still
        reads the model ends without an answer) is no failure."""
        with warnings.catch_warnings(), _children_reaped(solver, watch):
            warnings.simplefilter("ignore")
            with _stdout_silenced():
                try:
                    prob.solve(solver)
                except pulp.PulpSolverError:
                    if watch.stopped:
                        return False
                    raise
        return True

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

    def run(self, lowered: Lowering, time_limit: float | None, watch: Watch) -> bool:
        """PuLP keeps the answer on the problem itself; whether there is one."""
        return self._run(lowered.problem, self._solver(time_limit, watch, warm=lowered.model.start is not None), watch)

    def read_back(self, lowered: Lowering, answer: bool) -> Result:
        if not answer:
            return Result(Status.UNKNOWN, message="stopped before it answered")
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
        watch = Watch()  # watched like the search, for the same clean-up on SIGTERM
        watched(lambda: self._run(lowering.problem, self._solver(None, watch, mip=False), watch), watch, None)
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
