"""Progress inside a horizon: a running solve reports a line every 2 s (backends/base.py, PROGRESS_EVERY),
counted over a solve of fixed length (the solver's own time limit), never timed."""

from __future__ import annotations

import re

import pytest

from itmp_cli.backends.base import PROGRESS_EVERY, Watch
from itmp_cli.bench.scenarios import generate, write
from itmp_cli.plan import Objective
from itmp_cli.planning.attempt import criterion, steps
from itmp_cli.planning.lazy import Solving, solving_line
from itmp_cli.planning.planner import Planner
from itmp_cli.planning.request import Request
from itmp_cli.planning.run import check_mission, load_texts

SOLVE_S = 9.0
"""The solve's time limit: a line every 2 s gives 4 lines; one may slip on a loaded machine."""
LINE = re.compile(r"^horizon 25: solving, incumbent (\d+)(, bound (\d+(\.\d{1,3})?), gap \d+\.\d%)?, \d+\.\d\d s$")


@pytest.fixture(scope="module")
def horizon_25(tmp_path_factory):
    """The fleet mission of three robots and four jobs, whose horizon 25 every solver searches for minutes."""
    spec, world = write(generate("fleet", 34), tmp_path_factory.mktemp("fleet"))
    mission, w = load_texts(spec.read_text(), str(spec), world.read_text(), str(world))
    mission, _ = check_mission(mission, w)
    horizons = Planner(mission, w, Request(solver="cpsat")).prepare()
    assert steps(horizons.prior.first) == 25
    return horizons


@pytest.mark.parametrize("solver", ["cpsat", "highs", "z3"])
def test_a_running_solve_reports_every_two_seconds(horizon_25, solver: str) -> None:
    encoding = horizon_25.encode(25)
    motion = criterion(encoding, Objective.MANHATTAN)
    encoding.model.minimise(motion)
    horizon_25.accelerate(encoding, Objective.MANHATTAN, motion, None)  # the bound row and the first plan as a start
    lines: list[str] = []
    solving = Solving(solver, SOLVE_S, lines.append)
    result = solving.solve(encoding, optimise=True)
    assert result.status.has_plan  # (the attempt keeps the start where a stopped solver hands back worse)
    ticks = [line for line in lines if "solving" in line]
    assert PROGRESS_EVERY == 2.0 and len(ticks) >= SOLVE_S // PROGRESS_EVERY - 1, lines
    assert all(LINE.match(line) for line in ticks), ticks  # the first plan is the incumbent from the start


def test_a_progress_line_is_rounded_as_the_output() -> None:
    watch = Watch(33200.000000000004)
    watch.improved(bound=25.999999999999996)
    assert solving_line(7, watch, 3.14159) == "horizon 7: solving, incumbent 33200, bound 26, gap 99.9%, 3.14 s"
    watch.improved(33300.0, bound=24779.999999999996)  # an incumbent only falls, a bound only rises
    assert solving_line(7, watch, 3.14159) == "horizon 7: solving, incumbent 33200, bound 24780, gap 25.4%, 3.14 s"
