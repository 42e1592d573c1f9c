"""A mission planned from the texts of its two files, for callers that plan many (``itmp batch``):
the steps ``itmp plan`` takes between reading the files and printing, with no printing."""

from __future__ import annotations

import time
from typing import Any

from ..plan import Plan
from ..spec import ast
from ..world import World
from .request import Request


def check_mission(mission: ast.Mission, world: World) -> tuple[ast.Mission, list[str]]:
    """What ``itmp plan`` checks before planning: every name the mission uses is in the world
    (InputError otherwise); the mission with its objects by id, and the warnings it would print."""
    from ..check.diagnose import resolved, warnings_for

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


def plan_texts(
    spec_text: str, spec_path: str, world_text: str, world_path: str, request: Request, started: float | None = None
) -> tuple[Plan, list[str]]:
    """Parse, check and plan; the plan and the warnings. The time limit counts from ``started``
    (default: now), so parsing is part of it, as in ``itmp plan``."""
    from ..spec import parse_formula
    from ..world import parse_world
    from .planner import Planner

    started = time.monotonic() if started is None else started
    mission = ast.Mission(parse_formula(spec_text, spec_path), spec_path, spec_text)
    world = parse_world(world_text, world_path)
    mission, warnings = check_mission(mission, world)
    return Planner(mission, world, request, started=started).plan(), warnings
