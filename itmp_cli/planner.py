"""From a parsed mission and a world to a checked plan: horizon search, solves, extraction, verification."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Callable

from .backends import Result, Status, get_backend
from .diagnose import infeasibility_reasons
from .errors import InputError, NoPlanError, SolverError, VerificationError
from .bounds import chain_stages, stages_cost
from .model.core import LinExpr, Model, ge, le
from .model.encoder import FORMULATIONS, Encoding
from .firstplan import geometric_plan
from .geometry import side_rule_holds
from .plan import Plan, Waypoint
from .spec import ast
from .spec.format import format_formula
from .verify import trace_tasks, verify_plan
from .world import Rect, World

OBJECTIVES = ("manhattan", "euclidean", "waypoints", "feasible")
IMPROVEMENT = 1e-6
"""Relative decrease of the optimum that counts as an improvement in the horizon search."""
EUCLIDEAN_DIRECTIONS = 8
"""Initial directions of the polygonal approximation: relative error at most 1 − cos(π/8) ≈ 7.6 %."""
EUCLIDEAN_MAX_ROUNDS = 40


DEFAULT_MAX_HORIZON = 30


def parse_objectives(text: str) -> tuple[str, ...]:
    """``waypoints,manhattan`` → ('waypoints', 'manhattan'); ``waypoints`` alone means fewest, then shortest."""
    kinds = tuple(part.strip() for part in text.split(",") if part.strip())
    unknown = [k for k in kinds if k not in OBJECTIVES]
    if not kinds or unknown:
        raise InputError(f"unknown objective '{text}'; choose from {', '.join(OBJECTIVES)}, or a comma-separated sequence")
    if len(set(kinds)) != len(kinds):
        raise InputError(f"objective '{text}' names a criterion twice")
    if "feasible" in kinds and len(kinds) > 1:
        raise InputError("'feasible' cannot be combined with other objectives")
    if "euclidean" in kinds[:-1]:
        raise InputError("'euclidean' can only be the last objective of a sequence")
    return ("waypoints", "manhattan") if kinds == ("waypoints",) else kinds


@dataclass(frozen=True)
class Request:
    objective: str = "manhattan"
    horizon: int | None = None
    max_horizon: int | None = None
    """Largest K the search tries; by default DEFAULT_MAX_HORIZON, or the first plan's horizon if larger."""
    solver: str = "cbc"
    time_limit: float | None = None
    formulation: str = "tight"
    gap: float = 0.001
    """Relative gap at which the Euclidean refinement stops."""
    always_solve: bool = False
    """Call the solver even when the exact-geometry plan already meets the lower bound."""


@dataclass
class Attempt:
    """One horizon's model and what the solver made of it."""

    encoding: Encoding
    result: Result
    scores: tuple[float, ...] = ()
    """The value of each objective of the sequence, for lexicographic comparison."""
    euclidean: dict[str, float] | None = None
    """For a Euclidean objective: the proven lower bound, the relative gap and the number of rounds."""
    settled: bool = False
    """The exact-geometry first plan was taken as it is, without a solve."""


class Planner:
    def __init__(self, mission: ast.Mission, world: World, request: Request, progress: Callable[[str], None] | None = None):
        self.kinds = parse_objectives(request.objective)
        if not 0 < request.gap < 1:
            raise InputError("--gap must lie strictly between 0 and 1")
        if request.horizon is not None and request.horizon < 1:
            raise InputError("--horizon must be at least 1")
        if request.formulation not in FORMULATIONS:
            raise InputError(f"unknown formulation '{request.formulation}'; choose one of: {', '.join(FORMULATIONS)}")
        if request.max_horizon is not None and request.max_horizon < 1:
            raise InputError("--max-horizon must be at least 1")
        self.mission, self.world, self.request = mission, world, request
        self.backend = get_backend(request.solver)
        self.progress = progress or (lambda _msg: None)
        self.deadline = None if request.time_limit is None else time.monotonic() + request.time_limit
        self.build_ms = 0.0
        self.solve_ms = 0.0
        self.solver_used = False
        """Whether the back end was called at all (exact geometry can settle a plan without it)."""
        self.search_cut_short: int | None = None
        """The horizon at which the time limit stopped the search for a better plan, if it did."""
        self.last: Attempt | None = None
        """The attempt solved last (the bench reports its model's size)."""
        self.chosen: Attempt | None = None
        """The attempt whose plan was printed."""
        self.bound: float | None = None
        self.first: list[Waypoint] | None = None
        started = time.perf_counter()
        geometry = request.formulation != "slides"  # the slides had no exact geometry
        found = geometric_plan(mission, world) if geometry and self.kinds != ("feasible",) else None
        self.first = None if found is None else found[0]
        forced = chain_stages(mission.formula, world)
        if forced:
            # The first plan follows the cheapest visit of its chain; when that is the forced chain,
            # its length is the chain's cost and the chain need not be solved twice.
            cost = found[1] if found is not None and found[2] == forced else stages_cost(forced, world)
            if cost is None:
                tasks = " U ".join(format_formula(stage.task) for stage in forced)
                what = f"the tasks {tasks} cannot be reached in this order" if len(forced) > 1 else f"the task {tasks} cannot be reached"
                self._raise_no_plan(f"{what} (exact shortest paths)")
            if geometry and self.kinds[0] == "manhattan":
                self.bound = cost
        self.build_ms += (time.perf_counter() - started) * 1000
        self.max_horizon = request.max_horizon or max(DEFAULT_MAX_HORIZON, len(self.first or ()) - 1)

    def _remaining(self) -> float | None:
        if self.deadline is None:
            return None
        return max(self.deadline - time.monotonic(), 0.01)

    def encode(self, horizon: int) -> Encoding:
        started = time.perf_counter()
        encoding = Encoding(self.mission.formula, self.world, horizon, sorted(self.mission.objects()), self.request.formulation)
        self.build_ms += (time.perf_counter() - started) * 1000
        return encoding

    def attempt(self, horizon: int, beat: float | None = None) -> Attempt:
        """Build and solve one horizon: each objective of the sequence in turn, the earlier ones held fixed.

        With ``beat``, only plans whose first criterion is better than it are wanted: the horizon
        search asks a larger horizon for an improvement, and "none" is an answer the solver can prove
        by pruning against the cutoff rather than by finding the old optimum again.
        """
        self.progress(f"horizon {horizon}: solving")
        encoding = self.encode(horizon)
        if self.kinds == ("feasible",):
            result = self._solve(encoding, optimise=False)
            self.last = Attempt(encoding, result, (0.0,))
            return self.last
        geometric = self._settled_by_geometry(encoding)
        if geometric is not None:
            self.last = Attempt(encoding, geometric, (float(geometric.objective),), settled=True)
            return self.last
        results: list[Result] = []
        scores: list[float] = []
        euclidean = None
        for i, kind in enumerate(self.kinds):
            if kind == "euclidean":
                result, euclidean = self._euclidean(encoding)
            else:
                expr = encoding.motion if kind == "manhattan" else encoding.moving_steps()
                encoding.model.minimise(expr)
                if i == 0:
                    self._accelerate(encoding, horizon, kind, expr, beat)
                result = self._solve(encoding, optimise=True)
            if not result.status.has_plan:
                if results and result.status is Status.UNKNOWN:
                    # A limit in a later criterion: keep the plan of the earlier ones, unproven.
                    results.append(replace(results[-1], status=Status.FEASIBLE))
                    euclidean = None if kind == "euclidean" else euclidean
                    break
                results.append(result)
                break
            results.append(result)
            score = float(round(result.objective)) if kind == "waypoints" else float(result.objective)
            scores.append(score)
            if i < len(self.kinds) - 1:  # hold this criterion at its optimum for the next ones
                encoding.model.add(le(expr, score + IMPROVEMENT * max(1.0, abs(score))))
                encoding.start_plan = encoding.trace(result.values)  # it meets the held row: a start
                encoding.model.start = encoding.start_from(encoding.start_plan)
        final = results[-1]
        if final.status.has_plan:
            status = Status.OPTIMAL if all(r.status is Status.OPTIMAL for r in results) else Status.FEASIBLE
            if euclidean is not None and euclidean["gap"] > self.request.gap:
                status = Status.FEASIBLE
            final = Result(status, final.values, scores[0], sum(r.solve_ms for r in results))
        self.last = Attempt(encoding, final, tuple(scores), euclidean)
        return self.last

    def _settled_by_geometry(self, encoding: Encoding) -> Result | None:
        """The first plan itself, when Manhattan length is the whole objective and the plan meets the
        exact lower bound: no plan of any horizon is shorter, so a solver would have nothing to search.

        The plan is still checked against the whole mission before it is printed, like every plan.
        """
        if self.request.always_solve or self.kinds != ("manhattan",) or self.first is None:
            return None
        if len(self.first) > encoding.K + 1:
            return None
        values = encoding.start_from(_padded(self.first, encoding.K))
        if values is None:
            return None
        result = Result(Status.OPTIMAL, values, encoding.motion.value(values))
        return result if self._meets_bound(result) else None

    def model_to_export(self) -> Model:
        """The printed plan's model as a solver gets it. Where the geometry settled the plan, the model
        was never completed for a solver: the objective, the bound cut, every obstacle and the plan as
        start are added now, so that the exported model's optimum is the printed plan's length."""
        if self.chosen is None:
            raise ValueError("plan() has not chosen a plan yet")
        encoding = self.chosen.encoding
        if self.chosen.settled:
            encoding.model.minimise(encoding.motion)
            self._accelerate(encoding, encoding.K, "manhattan", encoding.motion, None)
            for name in encoding.obstacles:
                encoding.add_obstacle(name)
            encoding.model.start = encoding.start_from(encoding.start_plan)
        return encoding.model

    def _accelerate(self, encoding: Encoding, horizon: int, kind: str, expr: LinExpr, beat: float | None) -> None:
        """Exact geometry: the lower-bound cut on the Manhattan length, and the first plan as a start;
        or, with ``beat``, the cutoff row that asks for a strictly better plan (no start meets it)."""
        if kind == "manhattan" and self.bound is not None:  # valid at every horizon; the solver may stop there
            encoding.model.add(ge(encoding.motion, self.bound))
        if beat is not None:
            # strictly better for a single criterion; for a sequence, a tie may still win on a later one.
            # Half the margin _improves asks for: an answer on the cutoff within the solver's tolerance
            # is then a tie, and the smaller horizon keeps it.
            margin = IMPROVEMENT * max(1.0, abs(beat))
            encoding.model.add(le(expr, beat - margin / 2 if len(self.kinds) == 1 else beat + margin))
        if self.first is not None and len(self.first) <= horizon + 1:
            if encoding.formulation == "tight":
                for name in _obstacles_between_tasks(self.first, encoding.obstacles):
                    encoding.add_obstacle(name)
            if beat is None:  # the first plan does not meet a cutoff below it
                encoding.start_plan = _padded(self.first, horizon)
                encoding.model.start = encoding.start_from(encoding.start_plan)

    def _euclidean(self, encoding: Encoding) -> tuple[Result, dict[str, float]]:
        """Minimise the polygonal lower approximation, cutting along the plan's own directions, until the
        true length of the plan and the proven bound agree within the gap."""
        encoding.model.minimise(encoding.euclidean_lengths(EUCLIDEAN_DIRECTIONS))
        encoding.start_plan = encoding.model.start = None  # a start would lack the new length variables
        rounds, solve_ms = 0, 0.0
        best: tuple[Result, dict[str, float]] | None = None
        while True:
            rounds += 1
            result = self._solve(encoding, optimise=True)
            solve_ms += result.solve_ms
            if not result.status.has_plan:
                if best is not None and result.status is Status.UNKNOWN:  # a limit: keep the last round
                    return replace(best[0], status=Status.FEASIBLE, solve_ms=solve_ms), best[1]
                return result, {}
            steps = encoding.steps_of(result.values)
            length = math.fsum(math.hypot(dx, dy) for dx, dy in steps)
            bound = result.objective if result.status is Status.OPTIMAL else 0.0
            gap = 0.0 if length <= 1e-9 else max(0.0, (length - bound) / length)
            best = (Result(result.status, result.values, length, solve_ms),
                    {"length": length, "bound": bound, "gap": gap, "rounds": float(rounds)})
            if gap <= self.request.gap or rounds >= EUCLIDEAN_MAX_ROUNDS:
                break
            new = [encoding.add_length_cut(math.atan2(dy, dx)) for dx, dy in steps if math.hypot(dx, dy) > 1e-9]
            if not any(new):
                break
        return best

    def _solve(self, encoding: Encoding, optimise: bool) -> Result:
        """Solve; while the plan runs into obstacles not yet in the model, add them and solve again.

        Leaving out rows only relaxes the model, so a plan that collides with nothing is optimal for
        the full model too, and an infeasible relaxation proves the full model infeasible.
        """
        solve_ms = 0.0
        self.solver_used = True
        while True:
            result = self.backend.solve(encoding.model, time_limit=self._remaining(), optimise=optimise)
            self.solve_ms += result.solve_ms
            solve_ms += result.solve_ms
            if result.status is Status.ERROR:
                raise SolverError(f"{self.backend.name} failed: {result.message or 'no details'}")
            if result.status is Status.UNKNOWN and encoding.model.start is not None:
                # The limit came first; the start is a checked plan of this very model.
                start = encoding.model.start
                result = Result(Status.FEASIBLE, dict(start), encoding.model.objective.value(start), result.solve_ms)
            hits = encoding.collisions(result.values) if result.status.has_plan else []
            if not hits:
                return replace(result, solve_ms=solve_ms)
            self.progress(f"horizon {encoding.K}: adding {len(hits)} obstacle(s)")
            for name in hits:
                encoding.add_obstacle(name)
            encoding.model.start = None if encoding.start_plan is None else encoding.start_from(encoding.start_plan)

    def search(self) -> Attempt:
        """The fixed horizon, or the smallest feasible one raised while the optimum improves."""
        if self.request.horizon is not None:
            found = self.attempt(self.request.horizon)
            self._raise_for(found.result, self.request.horizon)
            return found
        best: Attempt | None = None
        lowest = 1
        if self.first is not None and len(self.first) - 1 <= self.max_horizon:
            # A plan exists at the first plan's horizon, and padding with Stay steps never makes a
            # length or a waypoint count worse: start there (for Manhattan it is globally optimal).
            lowest = len(self.first) - 1
        for horizon in range(lowest, self.max_horizon + 1):
            current = self.attempt(horizon, None if best is None else best.scores[0])
            status = current.result.status
            if status is Status.INFEASIBLE:
                if best is not None:
                    break
                continue
            if not status.has_plan:  # a limit was reached
                if best is not None:
                    self.search_cut_short = horizon
                    break
                self._raise_for(current.result, horizon)
            if best is not None and not _improves(current.scores, best.scores):
                if status is not Status.OPTIMAL and self.deadline is not None:  # a limit left this horizon unproven
                    self.search_cut_short = horizon
                break
            best = current
            if self.kinds == ("feasible",) or self._meets_bound(current.result):
                break
        if best is None:
            self._raise_for(Result(Status.INFEASIBLE), self.max_horizon)
        return best

    def _meets_bound(self, result: Result) -> bool:
        """A plan as short as the geometric lower bound: no plan of any horizon does better."""
        return (
            self.bound is not None
            and result.status.has_plan
            and result.objective is not None
            and result.objective <= self.bound + IMPROVEMENT * max(1.0, self.bound)
        )

    def _raise_no_plan(self, headline: str) -> None:
        why = "".join(f"\n  - {r}" for r in infeasibility_reasons(self.mission, self.world))
        raise NoPlanError(headline + why)

    def _raise_for(self, result: Result, horizon: int) -> None:
        if result.status.has_plan:
            return
        if result.status is Status.INFEASIBLE:
            scope = f"horizon {horizon}" if self.request.horizon is not None else f"any horizon up to {horizon}"
            self._raise_no_plan(f"no plan satisfies the mission within {scope} (steps keep to the side rule of docs/encoding.md)")
        raise SolverError(f"{self.backend.name} reached the time limit at horizon {horizon} without finding a plan")

    def plan(self) -> Plan:
        found = self.chosen = self.search()
        waypoints = found.encoding.trace(found.result.values)
        plan = Plan(
            waypoints=waypoints,
            status=self._status(found.result).value,
            objective_kind=",".join(self.kinds),
            objective_value=found.scores[0],
            solver=self.backend.name,
            solver_used=self.solver_used,
            build_ms=self.build_ms,
            solve_ms=self.solve_ms,
            bound=self.bound if found.euclidean is None or len(self.kinds) > 1 else found.euclidean["bound"],
            optimality=self._optimality(found.result),
            values=dict(zip(self.kinds, found.scores)),
            refinement=None if found.euclidean is None else {k: found.euclidean[k] for k in ("gap", "rounds")},
        )
        plan.tasks = trace_tasks(self.mission.formula, self.world, plan.to_json(timing=False))
        violations = verify_plan(self.mission.formula, self.world, plan.to_json(timing=False))
        if violations:
            raise VerificationError(
                "internal error: the solver's plan failed the independent check (please report this)",
                [str(v) for v in violations],
            )
        plan.verified = True
        return plan

    def _status(self, result: Result) -> Status:
        """A Manhattan plan that meets the bound is optimal, proven by the bound, even if the solver stopped early."""
        if self.kinds == ("manhattan",) and self._meets_bound(result):
            return Status.OPTIMAL
        return result.status

    def _optimality(self, result: Result) -> str | None:
        if self._status(result) is not Status.OPTIMAL:
            return None
        return "global" if self._meets_bound(result) else "horizon"


def _obstacles_between_tasks(plan: list[Waypoint], obstacles: dict[str, Rect]) -> list[str]:
    """Obstacles in the way of a straight step between consecutive task poses of a plan.

    A lazy model would add them in its first rounds anyway (the solver's first answer tends to cut
    straight across); adding them up front saves those rounds.
    """
    poses = [(w.x, w.y) for w in plan if w.k == 0 or w.primitive in ("PickUp", "DropOff")] + [(plan[-1].x, plan[-1].y)]
    return sorted(name for name, r in obstacles.items() for a, b in zip(poses, poses[1:]) if not side_rule_holds(a, b, r))


def _padded(waypoints: list[Waypoint], horizon: int) -> list[Waypoint]:
    """The plan extended to ``horizon`` steps by staying put at the end."""
    last = waypoints[-1]
    stays = [replace(last, k=k, primitive="Stay", object=None, target=None) for k in range(len(waypoints), horizon + 1)]
    return waypoints + stays


def _improves(new: tuple[float, ...], old: tuple[float, ...]) -> bool:
    """Lexicographically better by more than the tolerance."""
    for a, b in zip(new, old):
        if a < b - IMPROVEMENT * max(1.0, abs(b)):
            return True
        if a > b + IMPROVEMENT * max(1.0, abs(b)):
            return False
    return False
