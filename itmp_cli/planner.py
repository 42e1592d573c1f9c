"""From a parsed mission and a world to a checked plan: horizon search, solves, extraction, verification."""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Callable

from .backends import Result, Status, get_backend
from .diagnose import infeasibility_reasons
from .errors import InputError, NoPlanError, SolverError, VerificationError
from .bounds import manhattan_lower_bound
from .model.core import ge, le
from .model.encoder import FORMULATIONS, Encoding
from .firstplan import geometric_plan
from .plan import Plan, Waypoint
from .spec import ast
from .verify import trace_tasks, verify_plan
from .world import World

OBJECTIVES = ("manhattan", "feasible", "waypoints")
IMPROVEMENT = 1e-6
"""Relative decrease of the optimum that counts as an improvement in the horizon search."""


@dataclass(frozen=True)
class Request:
    objective: str = "manhattan"
    horizon: int | None = None
    max_horizon: int = 30
    solver: str = "cbc"
    time_limit: float | None = None
    formulation: str = "tight"


@dataclass
class Attempt:
    """One horizon's model and what the solver made of it."""

    encoding: Encoding
    result: Result
    build_ms: float


class Planner:
    def __init__(self, mission: ast.Mission, world: World, request: Request, progress: Callable[[str], None] | None = None):
        if request.objective not in OBJECTIVES:
            raise InputError(f"unknown objective '{request.objective}'; choose one of: {', '.join(OBJECTIVES)}")
        if request.horizon is not None and request.horizon < 1:
            raise InputError("--horizon must be at least 1")
        if request.formulation not in FORMULATIONS:
            raise InputError(f"unknown formulation '{request.formulation}'; choose one of: {', '.join(FORMULATIONS)}")
        if request.max_horizon < 1:
            raise InputError("--max-horizon must be at least 1")
        self.mission, self.world, self.request = mission, world, request
        self.backend = get_backend(request.solver)
        self.progress = progress or (lambda _msg: None)
        self.deadline = None if request.time_limit is None else time.monotonic() + request.time_limit
        self.build_ms = 0.0
        self.solve_ms = 0.0
        self.last: Attempt | None = None
        self.bound: float | None = None
        self.first: list[Waypoint] | None = None
        if request.objective == "manhattan":
            started = time.perf_counter()
            self.bound = manhattan_lower_bound(mission, world)
            found = geometric_plan(mission, world) if self.bound is not None else None
            self.first = None if found is None else found[0]
            self.build_ms += (time.perf_counter() - started) * 1000

    def _remaining(self) -> float | None:
        if self.deadline is None:
            return None
        return max(self.deadline - time.monotonic(), 0.01)

    def encode(self, horizon: int) -> Encoding:
        started = time.perf_counter()
        encoding = Encoding(self.mission.formula, self.world, horizon, sorted(self.mission.objects()), self.request.formulation)
        self.build_ms += (time.perf_counter() - started) * 1000
        return encoding

    def attempt(self, horizon: int) -> Attempt:
        """Build and solve one horizon with the requested objective."""
        self.progress(f"horizon {horizon}: solving")
        build_before = self.build_ms
        encoding = self.encode(horizon)
        kind = self.request.objective
        if kind == "feasible":
            result = self._solve(encoding, optimise=False)
        elif kind == "manhattan":
            encoding.model.minimise(encoding.motion)
            if self.bound is not None:  # valid at every horizon; lets the solver stop at the bound
                encoding.model.add(ge(encoding.motion, self.bound))
            if self.first is not None and len(self.first) <= horizon + 1:
                encoding.model.start = encoding.start_from(_padded(self.first, horizon))
            result = self._solve(encoding, optimise=True)
        else:  # fewest GoTo steps, then the shortest such plan
            encoding.model.minimise(encoding.moving_steps())
            first = self._solve(encoding, optimise=True)
            result = first
            if first.status.has_plan:
                fewest = round(first.objective)
                encoding.model.add(le(encoding.moving_steps(), fewest))
                encoding.model.minimise(encoding.motion)
                second = self._solve(encoding, optimise=True)
                if second.status.has_plan:
                    status = Status.OPTIMAL if first.status is second.status is Status.OPTIMAL else Status.FEASIBLE
                    result = Result(status, second.values, float(fewest), first.solve_ms + second.solve_ms)
        self.last = Attempt(encoding, result, self.build_ms - build_before)
        return self.last

    def _solve(self, encoding: Encoding, optimise: bool) -> Result:
        result = self.backend.solve(encoding.model, time_limit=self._remaining(), optimise=optimise)
        self.solve_ms += result.solve_ms
        if result.status is Status.ERROR:
            raise SolverError(f"{self.backend.name} failed: {result.message or 'no details'}")
        return result

    def search(self) -> Attempt:
        """The fixed horizon, or the smallest feasible one raised while the optimum improves."""
        if self.request.horizon is not None:
            found = self.attempt(self.request.horizon)
            self._raise_for(found.result, self.request.horizon)
            return found
        if self.first is not None and len(self.first) - 1 <= self.request.max_horizon:
            # The geometric first plan is globally optimal: its horizon needs no search.
            return self.attempt(len(self.first) - 1)
        best: Attempt | None = None
        for horizon in range(1, self.request.max_horizon + 1):
            current = self.attempt(horizon)
            status = current.result.status
            if status is Status.INFEASIBLE:
                if best is not None:
                    break
                continue
            if not status.has_plan:  # a limit was reached
                if best is not None:
                    break
                self._raise_for(current.result, horizon)
            if best is not None and not _improves(current.result.objective, best.result.objective):
                break
            best = current
            if self.request.objective == "feasible" or self._meets_bound(current.result):
                break
        if best is None:
            self._raise_for(Result(Status.INFEASIBLE), self.request.max_horizon)
        return best

    def _meets_bound(self, result: Result) -> bool:
        """A proven optimum equal to the geometric lower bound: no horizon can do better."""
        return (
            self.bound is not None
            and result.status is Status.OPTIMAL
            and result.objective is not None
            and result.objective <= self.bound + IMPROVEMENT * max(1.0, self.bound)
        )

    def _raise_for(self, result: Result, horizon: int) -> None:
        if result.status.has_plan:
            return
        if result.status is Status.INFEASIBLE:
            scope = f"horizon {horizon}" if self.request.horizon is not None else f"any horizon up to {horizon}"
            reasons = infeasibility_reasons(self.mission, self.world)
            why = "".join(f"\n  - {r}" for r in reasons)
            raise NoPlanError(f"no plan satisfies the mission within {scope}{why}")
        raise SolverError(f"{self.backend.name} reached the time limit at horizon {horizon} without finding a plan")

    def plan(self) -> Plan:
        found = self.search()
        waypoints = found.encoding.trace(found.result.values)
        plan = Plan(
            waypoints=waypoints,
            status=found.result.status.value,
            objective_kind=self.request.objective,
            objective_value=found.result.objective or 0.0,
            solver=self.backend.name,
            build_ms=self.build_ms,
            solve_ms=self.solve_ms,
            bound=self.bound,
            optimality=self._optimality(found.result),
        )
        plan.tasks = trace_tasks(self.mission.formula, self.world, plan.to_json(timing=False))
        violations = verify_plan(self.mission.formula, self.world, plan.to_json(timing=False))
        if violations:
            raise VerificationError(
                "internal error: the solver's plan failed the independent check (please report this)",
                [f"k={v.k}: {v.message}" for v in violations],
            )
        plan.verified = True
        return plan


    def _optimality(self, result: Result) -> str | None:
        if result.status is not Status.OPTIMAL:
            return None
        return "global" if self._meets_bound(result) else "horizon"


def _padded(waypoints: list[Waypoint], horizon: int) -> list[Waypoint]:
    """The plan extended to ``horizon`` steps by staying put at the end."""
    last = waypoints[-1]
    stays = [replace(last, k=k, primitive="Stay", object=None, target=None) for k in range(len(waypoints), horizon + 1)]
    return waypoints + stays


def _improves(new: float | None, old: float | None) -> bool:
    if new is None or old is None:
        return False
    return new < old - IMPROVEMENT * max(1.0, abs(old))
