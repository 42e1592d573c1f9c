"""One horizon: build its model, then solve each objective of the sequence in turn, the earlier ones held."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace

from ..backends import Result, Status
from ..model.core import LinExpr, ge, le
from ..model.encoder import Encoding
from ..model.readback import Traces
from ..model.siderule import side_rule_holds
from ..plan import DECIMALS, HANDLING, Objective, Primitive, Waypoint
from ..spec import ast
from ..world import Rect, World
from .lazy import Solving
from .prior import CHANCE_TIE, Ceiling, Prior
from .refine import refine_euclidean
from .request import Request

IMPROVEMENT = 1e-6
"""Relative decrease of the optimum that counts as an improvement in the horizon search."""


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


COUNTS = (Objective.WAYPOINTS, Objective.MAKESPAN)
"""Criteria whose values are whole numbers (a count of steps, a step)."""


def criterion(encoding: Encoding, kind: Objective) -> LinExpr:
    """The linear expression a (non-Euclidean) criterion minimises."""
    if kind == Objective.MANHATTAN:
        return encoding.motion
    if kind == Objective.SUCCESS:
        assert encoding.chance is not None, "the chance rows are built for a success objective"
        return -encoding.chance.log_success
    return encoding.makespan() if kind == Objective.MAKESPAN else encoding.moving_steps()


def tolerance(value: float) -> float:
    """The slack within which two objective values count as equal."""
    return IMPROVEMENT * max(1.0, abs(value))


def meets(value: float, bound: float) -> bool:
    """Whether a plan's length meets a lower bound on every plan's: at most the output's rounding above it
    (one unit of its last decimal, ``plan.DECIMALS``, in whatever unit the world is), with the slack of
    ``tolerance`` for the sums. A bound that is not a whole number is the exact length rounded down to those decimals
    (oracle/bounds.py), and float sums in a metre world fall on either side of the decimal they stand
    for: 62.5 m may come out as 62.49999999999999 and its bound as 62.499. No plan is then shorter by
    more than the output can show, as in the same world in millimetres (docs/encoding.md)."""
    return value <= bound + 10.0**-DECIMALS + tolerance(bound)


class HorizonSolver:
    """Attempts at single horizons, sharing the mission, the prior knowledge and the back end."""

    def __init__(
        self,
        mission: ast.Mission,
        world: World,
        request: Request,
        kinds: tuple[Objective, ...],
        prior: Prior,
        solving: Solving,
        *,
        prefix: Sequence[Waypoint] = (),
        at_least: int = 0,
        ceiling: Ceiling | None = None,
    ):
        """``prefix``: waypoints every plan must begin with (a fallback continues its plan from the approach
        instant); ``at_least``: the search goes on at least up to this horizon (where a plan that crosses no
        door exists); ``ceiling``: the chance no plan exceeds, when the chance is asked for."""
        self.mission, self.world, self.request, self.kinds = mission, world, request, kinds
        self.prior, self.solving = prior, solving
        self.prefix, self.at_least, self.ceiling = list(prefix), at_least, ceiling
        self.chance = request.wants_chance()
        """The model carries the chance of success (planning/planner.py leaves the first plan as a start only)."""
        self.build_ms = 0.0
        self.last: Attempt | None = None
        """The attempt solved last (the bench reports its model's size)."""

    def encode(self, horizon: int) -> Encoding:
        started = time.perf_counter()
        # Blocking objects are modelled even where the mission does not name them: moving one out of the way is a plan.
        movable = self.mission.objects() | {o.id for o in self.world.objects if o.blocks}
        encoding = Encoding(
            self.mission.formula, self.world, horizon, sorted(movable), self.request.formulation, chance=self.chance
        )
        if encoding.chance is not None and self.request.min_success is not None:
            encoding.chance.at_least(self.request.min_success)
        if self.prefix and horizon >= len(self.prefix):
            encoding.fix_prefix(self.prefix)
        self.build_ms += (time.perf_counter() - started) * 1000
        return encoding

    def attempt(self, horizon: int, beat: float | None = None) -> Attempt:
        """Build and solve one horizon: each objective of the sequence in turn, the earlier ones held fixed.

        With ``beat``, only plans whose first criterion is better than it are wanted: the horizon
        search asks a larger horizon for an improvement, and "none" (CUTOFF) is an answer the solver
        can prove by pruning against the cutoff rather than by finding the old optimum again.
        """
        encoding = self.encode(horizon)
        if self.kinds == (Objective.FEASIBLE,):
            self.last = Attempt(encoding, self.solving.solve(encoding, optimise=False), (0.0,))
            return self.last
        geometric = self._settled_by_geometry(encoding)
        if geometric is not None:
            self.last = Attempt(encoding, geometric, (float(geometric.objective),), settled=True)
            return self.last
        results: list[Result] = []
        scores: list[float] = []
        euclidean = None
        for i, kind in enumerate(self.kinds):
            if kind == Objective.EUCLIDEAN:
                result, euclidean = refine_euclidean(self.solving, encoding, self.request.gap)
            else:
                expr = criterion(encoding, kind)
                encoding.model.minimise(expr)
                if i == 0:
                    self.accelerate(encoding, kind, expr, beat)
                result = self.solving.solve(encoding, optimise=True)
                if i == 0:
                    result = _no_worse_than_start(encoding, expr, result)
            if not result.status.has_plan:
                if results and result.status is Status.UNKNOWN:
                    # A limit in a later criterion: keep the plan of the earlier ones, unproven.
                    results.append(replace(results[-1], status=Status.FEASIBLE))
                    euclidean = None if kind == Objective.EUCLIDEAN else euclidean
                    break
                if beat is not None and result.status is Status.INFEASIBLE:
                    result = replace(result, status=Status.CUTOFF)  # nothing better than beat, which is a plan
                results.append(result)
                break
            results.append(result)
            score = float(round(result.objective)) if kind in COUNTS else float(result.objective)
            scores.append(score)
            if i < len(self.kinds) - 1:  # hold this criterion at its optimum for the next ones
                encoding.model.add(le(expr, score + tolerance(score)))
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
        first = self.prior.first
        if self.request.always_solve or self.kinds != (Objective.MANHATTAN,) or first is None:
            return None
        if steps(first) > encoding.K:
            return None
        values = encoding.start_from(padded(first, encoding.K))
        if values is None:
            return None
        result = Result(Status.OPTIMAL, values, encoding.motion.value(values))
        return result if self.meets_bound(result) else None

    def complete_for_export(self, attempt: Attempt) -> None:
        """Make the attempt's model what a solver would get. Where the geometry settled the plan, the
        model was never completed for a solver: the objective, the bound cut, every obstacle and the
        plan as start are added to it, so that the exported model's optimum is the printed plan's length."""
        if not attempt.settled:
            return
        encoding = attempt.encoding
        encoding.model.minimise(encoding.motion)
        self.accelerate(encoding, Objective.MANHATTAN, encoding.motion, None)
        for name in encoding.obstacles:
            encoding.add_obstacle(name)
        encoding.model.start = encoding.start_from(encoding.start_plan)
        attempt.settled = False  # completed: a second call adds nothing

    def accelerate(self, encoding: Encoding, kind: Objective, expr: LinExpr, beat: float | None) -> None:
        """Exact geometry: the lower-bound cut on the Manhattan length, and the first plan as a start;
        or, with ``beat``, the cutoff row that asks for a strictly better plan (no start meets it)."""
        bound, first, horizon = self.prior.bound, self.prior.first, encoding.K
        if kind == Objective.MANHATTAN and bound is not None:  # valid at every horizon; the solver may stop there
            encoding.model.add(ge(encoding.motion, bound))
        if beat is not None:
            # strictly better for a single criterion; for a sequence, a tie may still win on a later one.
            # Half the margin the search asks for: an answer on the cutoff within the solver's tolerance
            # is then a tie, and the smaller horizon keeps it.
            encoding.model.add(le(expr, beat - tolerance(beat) / 2 if len(self.kinds) == 1 else beat + tolerance(beat)))
        if first is not None and steps(first) <= horizon:
            if encoding.formulation == "tight" and not isinstance(first, dict):
                for name in _obstacles_between_tasks(first, encoding.obstacles):
                    encoding.add_obstacle(name)
            if beat is None:  # the first plan does not meet a cutoff below it
                encoding.start_plan = padded(first, horizon)
                encoding.model.start = encoding.start_from(encoding.start_plan)

    def meets_ceiling(self, attempt: Attempt) -> bool:
        """A plan as likely as the chance ceiling (and, with a length tie-break, as short as the ceiling's
        floor): no plan of any horizon does better (prior.chance_ceiling)."""
        found = self._exact_chance(attempt)
        if found is None or found[0] < self.ceiling.chance - CHANCE_TIE:
            return False
        if self.kinds[1:2] != (Objective.MANHATTAN,):
            return len(self.kinds) == 1
        floor = self.ceiling.floor(self.ceiling.chance)
        return floor is not None and found[1] <= floor + tolerance(floor)

    def below_ceiling(self, attempt: Attempt) -> bool:
        """A success plan less likely than the ceiling: a larger horizon may hold a likelier one."""
        found = self._exact_chance(attempt)
        return found is not None and found[0] < self.ceiling.chance - CHANCE_TIE

    def _exact_chance(self, attempt: Attempt) -> tuple[float, float] | None:
        """The exact chance of success and the Manhattan length of a success plan (check/chance.py); None
        when the chance is not the objective or there is no ceiling."""
        if self.ceiling is None or self.kinds[0] != Objective.SUCCESS or not attempt.result.status.has_plan:
            return None
        from ..check import chance

        traces = attempt.encoding.trace(attempt.result.values)
        points = [(w.x, w.y) for w in traces]  # one robot: doors and deadlines are refused for fleets
        crossed = chance.crossings(self.world, points)
        travelled = chance.length(points)
        likely = math.prod(chance.p_open(self.world, c.door) for c in crossed) * chance.deadline_chance(self.world, travelled)
        return likely, travelled

    def meets_bound(self, result: Result) -> bool:
        """A plan as short as the geometric lower bound: no plan of any horizon does better."""
        bound = self.prior.bound
        return bound is not None and result.status.has_plan and result.objective is not None and meets(result.objective, bound)


def _obstacles_between_tasks(plan: list[Waypoint], obstacles: dict[str, Rect]) -> list[str]:
    """Obstacles in the way of a straight step between consecutive task poses of a plan.

    A lazy model would add them in its first rounds anyway (the solver's first answer tends to cut
    straight across); adding them up front saves those rounds.
    """
    poses = [(w.x, w.y) for w in plan if w.k == 0 or w.primitive in HANDLING] + [(plan[-1].x, plan[-1].y)]
    return sorted(name for name, r in obstacles.items() for a, b in zip(poses, poses[1:]) if not side_rule_holds(a, b, r))


def _no_worse_than_start(encoding: Encoding, expr: LinExpr, result: Result) -> Result:
    """A solver stopped by the limit may hand back a plan worse than the start it was given (or none):
    the start is then the better answer, unproven like the solver's."""
    start = encoding.model.start
    if start is None or result.status not in (Status.FEASIBLE, Status.UNKNOWN):
        return result
    value = expr.value(start)
    if result.status is Status.FEASIBLE and result.objective is not None and result.objective <= value + tolerance(value):
        return result
    return Result(Status.FEASIBLE, dict(start), value, result.solve_ms)


def steps(plan: Traces) -> int:
    """The horizon of a plan: of one robot's waypoints, or of every robot's (they share their instants)."""
    return len(next(iter(plan.values())) if isinstance(plan, dict) else plan) - 1


def padded(waypoints: Traces, horizon: int) -> Traces:
    """The plan extended to ``horizon`` steps by staying put at the end (every robot's, with several)."""
    if isinstance(waypoints, dict):
        return {name: padded(ws, horizon) for name, ws in waypoints.items()}
    last = waypoints[-1]
    stays = [replace(last, k=k, primitive=Primitive.STAY, object=None, target=None) for k in range(len(waypoints), horizon + 1)]
    return waypoints + stays
