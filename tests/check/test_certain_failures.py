"""A reason for every "no plan" known before solving (check/diagnose.py, certain_failures): said as the
reason of exit 1 by ``itmp plan``, with no solve, and as a warning by ``itmp check``."""

from __future__ import annotations

import pytest

from itmp_cli.check.diagnose import certain_failures
from itmp_cli.errors import NoPlanError
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import parse_formula
from itmp_cli.spec.ast import Mission
from itmp_cli.world import World
from tests.conftest import run_itmp

MAZE = {
    "workspace": {"x": [0, 100], "y": [0, 100]},
    "robot": {"start": [5, 5], "size": 2},
    "obstacles": [
        {"name": "w1", "x": [10, 12], "y": [0, 90]},
        {"name": "w2", "x": [22, 24], "y": [10, 100]},
        {"name": "w3", "x": [34, 36], "y": [0, 90]},
        {"name": "w4", "x": [46, 48], "y": [10, 100]},
    ],
    "regions": {"start_zone": {"x": [0, 8], "y": [0, 8]}, "far": {"x": [90, 100], "y": [0, 100]}},
    "locations": {"goal": [80, 50], "dock1": [70, 20], "dock2": [70, 80]},
}
WORLD = World.model_validate(MAZE)


def failures(text: str) -> list[str]:
    return certain_failures(Mission(parse_formula(text)), WORLD)


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        # Round the four walls, up and down: nine straight steps to the goal, eight to the far strip.
        ("F[0,5] GoTo(goal)", "GoTo(goal) needs at least 9 steps from the start"),
        ("F[0,7] in(far) & F GoHome", "in(far) needs at least 8 steps"),
        ("F GoTo(goal) & G !in(start_zone)", "'G !in(start_zone)' is false at instant 0, at the start (5, 5)"),
        ("F (GoTo(goal) & theta = 45)", "'theta = 45' never holds: a heading is one of {0, 90, 180, 270}"),
        ("(GoTo(dock1) | GoTo(dock2)) U GoHome", "task atoms hold only at the instant a step ends"),
        ("x >= 50 U GoTo(goal)", "'x >= 50 U GoTo(goal)' is false at instant 0"),
        ("Y true", "'Y true' is false at instant 0"),
    ],
)
def test_each_certain_failure_is_named(text: str, reason: str) -> None:
    assert any(reason in found for found in failures(text)), failures(text)
    with pytest.raises(NoPlanError, match="no plan can satisfy the mission in this world") as error:
        Planner(Mission(parse_formula(text)), WORLD, Request(solver="cpsat")).plan()
    assert reason in str(error.value)


@pytest.mark.parametrize(
    "text",
    [
        "F[0,9] GoTo(goal)",  # nine steps are enough
        "F (GoTo(goal) | theta = 45)",  # the impossible heading is one way out of two
        "F GoTo(goal) & G !in(far)",  # the goal is not in far
        "y >= 0 U GoTo(goal)",  # holds at the start
        "F GoHome",
        "(GoTo(dock1) | GoTo(dock2)) U[0,3] GoHome | F GoHome",
    ],
)
def test_no_failure_is_claimed_where_a_plan_exists(text: str) -> None:
    assert failures(text) == []
    Planner(Mission(parse_formula(text)), WORLD, Request(solver="cpsat", max_horizon=12)).plan()


def test_max_horizon_below_the_first_plan_is_a_reason(tmp_path) -> None:
    (tmp_path / "m.ltl").write_text("F GoTo(goal)\n")
    (tmp_path / "w.yaml").write_text(__import__("yaml").safe_dump(MAZE))
    done = run_itmp("plan", tmp_path / "m.ltl", tmp_path / "w.yaml", "--max-horizon", "4")
    assert done.returncode == 1
    assert "--max-horizon 4 is below the 9 steps of a plan the geometry found" in done.stderr


def test_check_warns_before_any_solve(tmp_path) -> None:
    (tmp_path / "m.ltl").write_text("F[0,5] GoTo(goal)\n")
    (tmp_path / "w.yaml").write_text(__import__("yaml").safe_dump(MAZE))
    done = run_itmp("check", tmp_path / "m.ltl", tmp_path / "w.yaml")
    assert done.returncode == 0
    assert "needs at least 9 steps" in done.stderr and "so no plan exists" in done.stderr
