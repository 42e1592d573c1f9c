"""The one plan pipeline: a mission and its world in, bound and checked; planned; the plan checked;
the warnings. ``itmp plan`` calls it with the files it read, ``itmp batch`` (``plan_texts``) with the
texts of a manifest's task; it prints nothing."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..plan import Plan
from ..spec import ast
from ..world import World
from .request import Request

if TYPE_CHECKING:
    from .clock import Stop
    from .planner import Planner


def check_mission(mission: ast.Mission, world: World) -> tuple[ast.Mission, list[str]]:
    """What ``itmp plan`` checks before planning: every name the mission uses is in the world
    (InputError otherwise); the mission with its objects by id, and the warnings it would print."""
    from ..binding import resolved
    from ..oracle.diagnose import warnings_for

    mission = resolved(mission, world)
    return mission, warnings_for(mission, world)


def checked_request(options: dict[str, Any]) -> Request:
    """A request from option values, checked as the command line checks them (the solver's name too)."""
    from ..backends import solver_name

    if "solver" in options:
        options = {**options, "solver": solver_name(options["solver"])}
    request = Request(**options)
    request.objectives()
    return request


@dataclass(frozen=True)
class Planned:
    """A planned mission: the planner (for the printed plan's model, its search), the checked plan, and
    what the plan's status alone does not say (``plan_warnings``)."""

    planner: Planner
    plan: Plan
    warnings: list[str]


def plan_mission(
    mission: ast.Mission,
    world: World,
    request: Request,
    warn: Callable[[str], None],
    progress: Callable[[str], None] | None = None,
    started: float | None = None,
    stop: Stop | None = None,
) -> Planned:
    """Bind and check the mission (``check_mission``; its warnings go to ``warn`` at once, before the
    planning, which may end without a plan), then plan; ``Planner.plan`` has the independent checker
    judge the plan. The time limit counts from ``started`` (default: now); ``stop`` ends the search
    early, with the best checked plan so far, when a signal handler asks it to."""
    from .planner import Planner

    mission, warnings = check_mission(mission, world)
    for warning in warnings:
        warn(warning)
    planner = Planner(mission, world, request, progress, started=started, stop=stop)
    plan = planner.plan()
    return Planned(planner, plan, plan_warnings(planner, plan, request))


def load_texts(spec_text: str, spec_path: str, world_text: str, world_path: str) -> tuple[ast.Mission, World]:
    """The mission and the world parsed from their files' texts (``spec_path``, ``world_path``: how messages name them)."""
    from ..spec import parse_formula
    from ..world import parse_world

    return ast.Mission(parse_formula(spec_text, spec_path), spec_path, spec_text), parse_world(world_text, world_path)


def plan_texts(
    spec_text: str, spec_path: str, world_text: str, world_path: str, request: Request, started: float | None = None
) -> Planned:
    """Parse and plan (``plan_mission``), with every warning, the mission's own too, in ``warnings``. The
    time limit counts from ``started`` (default: now), so parsing is part of it, as in ``itmp plan``."""
    started = time.monotonic() if started is None else started
    mission, world = load_texts(spec_text, spec_path, world_text, world_path)
    warnings: list[str] = []
    planned = plan_mission(mission, world, request, warnings.append, started=started)
    return Planned(planned.planner, planned.plan, [*warnings, *planned.warnings])


def plan_warnings(planner: Planner, plan: Plan, request: Request) -> list[str]:
    """What the plan's status alone does not say: a chance of 0, a time limit that cut the proof or the
    search short, a --max-horizon that did (``itmp plan`` prints them, ``itmp batch`` records them)."""
    found = []
    if planner.hopeless is not None:
        found.append(
            f"no plan can succeed, so the chance decides nothing ({planner.hopeless.because}); the other objectives chose this plan"
        )
    elif plan.success is not None and plan.success["probability"] == 0:
        found.append("this plan cannot succeed: its chance is 0: no speed of the robot meets the deadline on this route")
    from .clock import TIME_LIMIT, phrase

    stopped = planner.stopped_by
    signalled = stopped is not None and stopped != TIME_LIMIT
    limited = signalled or (request.time_limit is not None and "euclidean" not in request.objective)  # else a gap may be why
    if plan.status == "feasible" and request.objective != "feasible" and limited:
        if signalled:
            found.append(
                f"{phrase(stopped)} stopped the search before this plan was proven optimal: it is the best checked plan "
                "found so far"
            )
        else:
            advice = (
                "a longer --time-limit may prove it"
                if plan.solver == "cpsat"
                else "another --solver may prove it sooner (docs/benchmarks.md compares them on pick-and-drop missions)"
            )
            found.append(f"the time limit stopped {plan.solver} before it proved this plan optimal; {advice}")
    elif planner.search_cut_short is not None:
        found.append(
            f"{phrase(stopped or TIME_LIMIT)} stopped the search at horizon {planner.search_cut_short}, so a larger "
            "horizon may still hold a better plan (optimality: horizon means this horizon only)"
        )
    elif planner.search_ran_out:
        found.append(
            f"the search stopped at --max-horizon {planner.max_horizon} before it could rule out a better plan "
            "at a larger horizon, so a larger --max-horizon may hold one (optimality: horizon means this horizon only)"
        )
    return found
