"""The commands' inputs: the mission and the world from files or standard input, and a plan file."""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError, VerificationError, WorldError
from .terminal import say

if TYPE_CHECKING:
    from ..spec import ast
    from ..world import World


DECLARED_UNITS = re.compile(r"^# Coordinates in (mm|m)\b", re.MULTILINE)
"""The line ``itmp import-map`` writes at the top of a world: the unit of its coordinates."""


def read_inputs(spec: Path, world_path: Path | None, margin: float | None = None) -> tuple[ast.Mission, World | None, str | None]:
    """The mission and the world (with ``--margin`` applied) as their files say, not yet bound to each other,
    and the units the world file declares (``DECLARED_UNITS``; None if it does not); either may be standard
    input (``-``), not both."""
    from ..io_util import STDIN, read_text, source_name
    from ..spec import load_formula
    from ..world import parse_world

    if str(spec) == STDIN and world_path is not None and str(world_path) == STDIN:
        raise InputError("only one of SPEC and WORLD can be '-' (standard input): give the other as a file")
    mission = load_formula(spec)
    if world_path is None:
        return mission, None, None
    text = read_text(world_path, "the world file", WorldError)
    world = parse_world(text, source_name(world_path))
    declared = DECLARED_UNITS.search(text)
    return mission, world if margin is None else world.with_margin(margin), None if declared is None else declared.group(1)


def load(
    spec: Path, world_path: Path | None, quiet: bool, foresee: bool = False, margin: float | None = None
) -> tuple[ast.Mission, World | None]:
    """``read_inputs``, the mission bound to the world (every name it uses checked), its warnings said unless
    ``quiet``; ``foresee`` also warns of what cannot hold in the world (``itmp plan`` says it as the reasons
    of its "no plan").

    For the commands that do not plan (check, verify, simulate): ``itmp plan`` binds through planning/run.py,
    which these must not load.
    """
    from ..binding import resolved
    from ..oracle.diagnose import warnings_for

    mission, world, _ = read_inputs(spec, world_path, margin)
    if world is not None:
        mission = resolved(mission, world)
    if not quiet:
        for warning in warnings_for(mission, world, foresee):
            say(f"warning: {warning}")
    return mission, world


def valid_plan(plan_file: Path, mission: ast.Mission, world: World, one_robot: bool = False) -> dict:
    """The plan file's JSON object (with ``one_robot``, one with a list of waypoints), judged by the
    independent checker (VerificationError, exit 4, if invalid)."""
    from ..check.verify import verify_plan
    from ..errors import LocatedInputError
    from ..io_util import read_json

    data = read_json(plan_file, "the plan", LocatedInputError)
    if not isinstance(data, dict):
        raise InputError(f"{plan_file}: a plan is a JSON object, as written by 'itmp plan --format json'")
    if one_robot and not isinstance(data.get("waypoints"), list):
        raise InputError(f"{plan_file}: a one-robot plan as written by 'itmp plan --format json' is needed")
    violations = verify_plan(mission.formula, world, data)
    if violations:
        raise VerificationError(f"{plan_file}: the plan is invalid", [str(v) for v in violations])
    return data
