"""What exact geometry knows before any solve: a checked first plan and a lower bound on the length.

Both come from oracle/ (docs/encoding.md, "Exact geometry"); the planner uses the first plan as the
search's first horizon and the solver's start, and the bound as a cut and a proof of optimality.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, replace

from pydantic import ValidationError

from ..check.chance import deadline_chance
from ..errors import NoPlanError
from ..model.readback import Traces
from ..oracle.bounds import chain_stages, reach_bound, stages_cost
from ..oracle.diagnose import certain_failures, infeasibility_reasons
from ..oracle.firstplan import geometric_plan
from ..oracle.tours import all_held, best_tour, ordered_chain, unordered_visits
from ..plan import Objective
from ..spec import ast
from ..spec.format import format_formula, format_number
from ..world import World


@dataclass(frozen=True)
class Prior:
    first: Traces | None = None
    """A plan of the whole mission along exact shortest legs, checked (with several robots, each one's
    waypoints by id); None when there is none."""
    bound: float | None = None
    """A lower bound on the Manhattan length of every plan of any horizon (Manhattan objectives only)."""
    build_ms: float = 0.0


def no_plan(mission: ast.Mission, world: World, headline: str, more: tuple[str, ...] = ()) -> NoPlanError:
    """The error for a mission with no plan, with the cheap reasons the diagnosis finds (and ``more``)."""
    reasons = [*infeasibility_reasons(mission, world), *more]
    return NoPlanError(headline + "".join(f"\n  - {r}" for r in reasons))


def compute_prior(
    mission: ast.Mission, world: World, kinds: tuple[Objective, ...], formulation: str, first_plan: bool = True
) -> Prior:
    """The first plan and the bound; raises NoPlanError when the forced task chain cannot be reached.
    Without ``first_plan`` only the bound is worked out (the chance ceiling needs a bound per set of doors).

    Two sources, both exact: the task chain the mission forces (oracle/bounds.py), and for tasks in
    no fixed order the cheapest tour over them (oracle/tours.py); the larger bound is kept, and the
    first plan of the one that gives it.
    """
    started = time.perf_counter()
    if len(world.robots) > 1:  # missions of tasks: a path-cover assignment and a job split (oracle/cover.py, allocation.py)
        from ..oracle.allocation import allocation

        found = allocation(mission, world) if formulation != "slides" and kinds != (Objective.FEASIBLE,) else None
        bound = found.bound if found is not None and kinds[0] == Objective.MANHATTAN else None
        first = found.first if found is not None else None
        return Prior(first, bound, (time.perf_counter() - started) * 1000)
    if certain_failures(mission, world):
        raise no_plan(mission, world, "no plan can satisfy the mission in this world, at any horizon")
    geometry = formulation != "slides"  # the slides had no exact geometry
    reached = reach_bound(mission.formula, world) if geometry and kinds[0] == Objective.MANHATTAN else None
    if geometry:
        toured = _tour_prior(mission, world, kinds, first_plan)
        if toured is not None:
            return replace(toured, bound=larger_bound(toured.bound, reached), build_ms=(time.perf_counter() - started) * 1000)
    found = geometric_plan(mission, world) if geometry and first_plan and kinds != (Objective.FEASIBLE,) else None
    bound = None
    forced = chain_stages(mission.formula, world)
    if forced:
        # The first plan follows the cheapest visit of its chain; when that is the forced chain,
        # its length is the chain's cost and the chain need not be solved twice.
        cost = found[1] if found is not None and found[2] == forced else stages_cost(forced, world)
        if cost is None:
            tasks = " U ".join(format_formula(stage.task) for stage in forced)
            what = (
                f"the tasks {tasks} cannot be reached in this order" if len(forced) > 1 else f"the task {tasks} cannot be reached"
            )
            raise no_plan(mission, world, f"{what} (exact shortest paths)")
        if geometry and kinds[0] == Objective.MANHATTAN:
            bound = cost
    return Prior(None if found is None else found[0], larger_bound(bound, reached), (time.perf_counter() - started) * 1000)


def larger_bound(bound: float | None, other: float | None) -> float | None:
    """The stronger of two lower bounds; a zero bound says nothing and is left out."""
    known = [b for b in (bound, other) if b]
    return max(known) if known else bound


def _tour_prior(mission: ast.Mission, world: World, kinds: tuple[Objective, ...], first_plan: bool) -> Prior | None:
    """Bound and first plan from the cheapest order of the mission's unordered tasks, when it has such
    tasks and their tour is at least as strong as the forced chain; raises NoPlanError when no order
    reaches them all. When the rule keeps every job's object in hand (tours.all_held), the bound's order is
    the first plan's, and the first plan meets the bound; otherwise the first plan follows the cheapest
    order of a one-object robot."""
    visits = unordered_visits(mission.formula, world)
    if visits is None:
        return None
    stages = chain_stages(mission.formula, world)
    forced = stages_cost(stages, world)
    if stages and forced is None:
        return None  # the chain the mission forces cannot be reached: compute_prior says so in its words
    bound = best_tour(visits, world, one_object=False)
    if bound is None:
        tasks = " & ".join(f"F {format_formula(v.task)}" for v in visits)
        raise no_plan(mission, world, f"the tasks {tasks} cannot all be reached (exact shortest paths)")
    if forced is not None and forced > bound.cost:
        return None  # the chain the mission forces says more
    first = None
    if first_plan and kinds != (Objective.FEASIBLE,):
        order = bound if all_held(visits) else best_tour(visits, world, one_object=True)
        found = None if order is None else geometric_plan(mission, world, chain_of=ordered_chain(visits, order))
        first = None if found is None else found[0]
    return Prior(first, bound.cost if kinds[0] == Objective.MANHATTAN else None)


ENUMERATED_DOORS = 6
"""Up to this many doors, the chance ceiling looks at every set of doors a plan may cross (2^n bounds);
beyond, at the one with every door open, which is weaker but as valid."""
CHANCE_TIE = 1e-6
"""Chances this close are one value: the precision a plan's chance is reported in, and the tolerance within
which solvers meet rows (a plan may be a hair shorter or longer than an exact length)."""


@dataclass(frozen=True)
class Ceiling:
    """An upper bound on the chance of success of every plan of any horizon (``chance_ceiling``)."""

    chance: float
    because: str
    """What gives it, in words: the doors and the deadline's chance at the shortest length."""
    sets: tuple[tuple[float, float], ...] = ()
    """Per set of doors a plan may cross: (the most such a plan's chance can be, the least its length can be)."""

    def floor(self, at_least: float) -> float | None:
        """A lower bound on the Manhattan length of every plan whose chance is at least ``at_least``: such a
        plan crosses a set of doors whose ceiling is that high. None when the geometry knows none."""
        floors = [floor for chance, floor in self.sets if chance >= at_least - CHANCE_TIE]
        return min(floors) if floors and min(floors) > 0 else None


def chance_ceiling(mission: ast.Mission, world: World) -> Ceiling:
    """An upper bound on the chance of success of every plan of any horizon.

    A plan whose crossed doors are exactly S succeeds with Π_{d in S} p_open(d) · P(deadline met at its
    length); it keeps the side rule against every other door, so it is a plan of the world with those
    doors closed, and its length is at least that world's lower bound L(S); the deadline's chance only
    falls with the length. The maximum over S of Π p_open · P(deadline at L(S)) bounds every plan, and a
    plan that reaches it crosses one of the sets that give it, so it is at least their smallest L(S) long.
    """
    names = [d.name for d in world.doors]
    enumerated = len(names) <= ENUMERATED_DOORS
    subsets = [set(c) for n in range(len(names) + 1) for c in itertools.combinations(names, n)] if enumerated else [set(names)]
    terms = []
    for opened in subsets:
        floor = _length_floor(mission, world, opened)
        if floor is None:
            continue
        doors = math.prod(d.p_open for d in world.doors if d.name in opened) if enumerated else 1.0
        deadline = deadline_chance(world, floor)
        terms.append((doors * deadline, doors, deadline, floor, opened))
    if not terms:
        return Ceiling(0.0, "no set of doors leads to a plan")
    best = max(t[0] for t in terms)
    reaching = [t for t in terms if t[0] >= best - CHANCE_TIE]
    chance, doors, deadline, floor, opened = min(reaching, key=lambda t: (t[3], sorted(t[4])))
    way = "through " + ", ".join(sorted(opened)) + f" ({doors:.2%} open)" if opened else "through no door"
    if world.deadline is not None:
        way += f", deadline {format_number(world.deadline)} s met at most {deadline:.2%} (length at least {format_number(floor)})"
    return Ceiling(best, way, tuple((t[0], t[3]) for t in terms))


def _length_floor(mission: ast.Mission, world: World, opened: set[str]) -> float | None:
    """A lower bound on the Manhattan length of the plans that cross only the doors of ``opened`` (0 when
    the geometry knows none); None when no such plan exists."""
    try:
        closed = world.with_doors_closed({d.name for d in world.doors} - opened, opened)
    except ValidationError:
        return 0.0  # a closed door over the start: nothing known about such plans, so nothing claimed
    try:
        return compute_prior(mission, closed, (Objective.MANHATTAN,), "tight", first_plan=False).bound or 0.0
    except NoPlanError:
        return None
