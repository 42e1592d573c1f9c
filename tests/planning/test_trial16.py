"""What a new-user trial of doors, speeds and deadlines found (issue 16): fallbacks in a world left certain,
fallbacks the solver cannot give, a world where every plan fails, and every field of `success` judged."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import run_itmp

from itmp_cli.check.verify import verify_plan
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import parse_formula
from itmp_cli.spec.ast import Mission
from itmp_cli.world import parse_world

GOTO = Mission(parse_formula("F GoTo(goal)"))

ONE_DOOR = """\
workspace: {x: [0, 10000], y: [0, 4000]}
robot:
  start: [1000, 2000]
  size: 400
SPEED
locations: {goal: [9000, 2000]}
DEADLINE
obstacles:
  - {name: ws, x: [4900, 5100], y: [0, 1500]}
  - {name: wn, x: [4900, 5100], y: [2500, 4000]}
doors:
  - {name: d1, x: [4900, 5100], y: [1500, 2500], p_open: 0.7}
"""
"""A wall across the workspace whose only way through is the door d1."""

SPEED = "  speed: {min: 1000, nominal: 1500, max: 2000, distribution: uniform}"

TWO_WAYS = """\
workspace: {x: [0, 10000], y: [0, 8000]}
robot:
  start: [1000, 2000]
  size: 400
  speed: {min: 1000, nominal: 1500, max: 2000, distribution: uniform}
locations: {goal: [9000, 2000]}
deadline: 6
obstacles:
  - {name: w1, x: [4900, 5100], y: [0, 1500]}
  - {name: w2, x: [4900, 5100], y: [2500, 5500]}
  - {name: w3, x: [4900, 5100], y: [6500, 8000]}
  - {name: rock, polygon: [[2000, 3000], [3000, 3000], [2500, 4000]]}
doors:
  - {name: d1, x: [4900, 5100], y: [1500, 2500], p_open: 0.5}
  - {name: d2, x: [4900, 5100], y: [5500, 6500], p_open: 0.9}
"""
"""d1 on the straight way, d2 far north: closed d1, the way through d2 is too long for the deadline."""


def _write(tmp_path: Path, text: str) -> tuple[Path, Path]:
    spec, world = tmp_path / "goto.ltl", tmp_path / "w.yaml"
    spec.write_text("F GoTo(goal)\n")
    world.write_text(text)
    return spec, world


def _json(result) -> dict:
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def test_success_through_the_only_door_without_a_deadline(tmp_path: Path) -> None:
    """The fallback's world (d1 closed) has no door and no deadline left: it was planned with objective
    success and refused ("need doors or a deadline"); now the plan comes with its contingency."""
    spec, world = _write(tmp_path, ONE_DOOR.replace("SPEED\n", "").replace("DEADLINE\n", ""))
    plan = _json(run_itmp("plan", spec, world, "--objective", "success", "--format", "json", "--no-timing"))
    assert plan["success"]["probability"] == pytest.approx(0.7)
    assert plan["success"]["contingencies"] == [{"door": "d1", "from_k": 0, "plan": "none", "probability": 0.0}]


def test_a_fallback_in_a_certain_world_is_planned_with_the_remaining_objectives() -> None:
    """With a gap at the north end, --horizon 1 forces the straight way through d1; closed, the fallback (any
    horizon, no door left, no deadline) is the shortest way round, planned for Manhattan length."""
    text = ONE_DOOR.replace("SPEED\n", "").replace("DEADLINE\n", "").replace("y: [2500, 4000]", "y: [2500, 3400]")
    world = parse_world(text)
    plan = Planner(GOTO, world, Request(objective="success", horizon=1)).plan().to_json(timing=False)
    (contingency,) = plan["success"]["contingencies"]
    assert contingency["plan"] != "none" and contingency["probability"] == 1.0
    route = [(w["x"], w["y"]) for w in contingency["plan"]]
    length = sum(abs(b[0] - a[0]) + abs(b[1] - a[1]) for a, b in zip(route, route[1:]))
    assert length == pytest.approx(8000 + 2 * (3600 - 2000))  # up to y = 3400 + 200, across, down
    assert plan["success"]["with_fallbacks"] == pytest.approx(1.0)
    assert verify_plan(GOTO.formula, world, plan) == []


def test_a_fallback_with_no_chance_is_none_and_says_why(tmp_path: Path) -> None:
    """Closed d1, every way through d2 is too long for the deadline: the fallback has chance 0 under
    --objective success, which ended in exit 3; now it is "none", with the reason in the table."""
    spec, world = _write(tmp_path, TWO_WAYS)
    result = run_itmp("plan", spec, world, "--objective", "success")
    assert result.returncode == 0, result.stderr
    assert "if closed  d1 (seen at k=0): no fallback has a chance above 0 (through d2 (90.00% open), deadline 6 s" in (
        result.stdout
    )
    plan = _json(run_itmp("plan", spec, world, "--objective", "success", "--format", "json"))
    (contingency,) = plan["success"]["contingencies"]
    assert contingency["plan"] == "none" and contingency["reason"].startswith("no fallback has a chance above 0")


def test_a_fallback_the_solver_cannot_give_does_not_lose_the_plan(tmp_path: Path) -> None:
    """The main plan is settled by exact geometry; the fallback needs a solver, and CP-SAT declines a model
    with a slanted polygon edge (a SolverError, which ended the run with exit 3)."""
    spec, world = _write(tmp_path, TWO_WAYS)
    plan = _json(run_itmp("plan", spec, world, "--solver", "cpsat", "--format", "json"))
    assert plan["success"]["probability"] == pytest.approx(0.5 * 2 / 3, abs=1e-6)
    (contingency,) = plan["success"]["contingencies"]
    assert contingency["plan"] == "none" and contingency["reason"].startswith("no fallback found: cpsat failed")
    result = run_itmp("plan", spec, world, "--solver", "cpsat")
    assert "if closed  d1 (seen at k=0): no fallback found: cpsat failed" in result.stdout


def test_when_no_plan_can_succeed_the_remaining_objectives_decide(tmp_path: Path) -> None:
    """A 3 s deadline no plan can meet (8000 at most 2000/s): the chance ceiling is 0, so --objective success
    gives the shortest plan at once, chance 0, with a warning, instead of "no plan" after a long search."""
    spec, world = _write(tmp_path, ONE_DOOR.replace("SPEED", SPEED).replace("DEADLINE", "deadline: 3"))
    result = run_itmp("plan", spec, world, "--objective", "success", "--format", "json", "--no-timing")
    plan = _json(result)
    assert plan["objective"]["kind"] == "success,manhattan"
    assert plan["objective"]["values"] == {"manhattan": 8000.0, "success": 0.0}
    assert plan["objective"]["value"] == 0.0 and plan["success"]["probability"] == 0.0
    assert "warning: no plan can succeed, so the chance decides nothing (through d1 (70.00% open), deadline 3 s" in (
        result.stderr
    )
    assert plan["solver"]["used"] is False  # the geometry settles the shortest plan; no horizon searched
    assert verify_plan(GOTO.formula, parse_world(world.read_text()), plan) == []
    result = run_itmp("plan", spec, world, "--min-success", "0.1")
    assert result.returncode == 1 and "no plan succeeds more often than 0.00%" in result.stderr


def _deadline_plan() -> tuple[dict, object]:
    world = parse_world(ONE_DOOR.replace("SPEED", SPEED).replace("DEADLINE", "deadline: 6"))
    return Planner(GOTO, world, Request()).plan().to_json(timing=False), world


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (lambda s: s["doors"][0].update(p_open=0.9), "success.doors[0].p_open is 0.9 but d1 gives 0.7"),
        (lambda s: s["doors"][0].update(k=2), "success.doors[0].k is 2 but d1 gives 1"),
        (lambda s: s["deadline"].update(seconds=60.0), "success.deadline.seconds is 60.0 but the world's deadline is 6"),
        (lambda s: s["deadline"].update(length=100.0), "success.deadline.length is 100.0 but the waypoints' length is 8000"),
        (lambda s: s.update(deadline=None), "success.deadline must be {seconds, length, probability}, got None"),
        (lambda s: s.pop("deadline"), "success.deadline is missing"),
        (lambda s: s.update(chance=1.0), "success.chance: unknown field"),
        (lambda s: s["contingencies"].clear(), "success.contingencies names doors [] but the plan may find ['d1'] closed"),
        (lambda s: s["contingencies"][0].update(reason=3), "a reason is text, given only with plan 'none'"),
    ],
)
def test_the_checker_recomputes_every_field_of_success(tmp_path: Path, edit, fragment: str) -> None:
    """A plan JSON with an edited `success` field was still "valid": each field is the waypoints' and the world's."""
    plan, world = _deadline_plan()
    assert verify_plan(GOTO.formula, world, plan) == []
    edit(plan["success"])
    messages = [v.message for v in verify_plan(GOTO.formula, world, plan)]
    assert any(fragment in m for m in messages), messages
    spec, world_file = _write(tmp_path, ONE_DOOR.replace("SPEED", SPEED).replace("DEADLINE", "deadline: 6"))
    plan_file = tmp_path / "plan.json"
    plan_file.write_text(json.dumps(plan))
    result = run_itmp("verify", spec, world_file, plan_file)
    assert result.returncode == 4 and fragment in result.stderr + result.stdout


def test_without_a_deadline_success_deadline_is_null() -> None:
    world = parse_world(ONE_DOOR.replace("SPEED\n", "").replace("DEADLINE\n", ""))
    plan = Planner(GOTO, world, Request()).plan().to_json(timing=False)
    assert plan["success"]["deadline"] is None and verify_plan(GOTO.formula, world, plan) == []
    plan["success"]["deadline"] = {"seconds": 6.0, "length": 8000.0, "probability": 1.0}
    messages = [v.message for v in verify_plan(GOTO.formula, world, plan)]
    assert any("success.deadline must be null: the world has no deadline" in m for m in messages), messages


@pytest.mark.parametrize(
    ("speed", "nominal"),
    [
        ("{min: 1000, max: 2000}", 1500.0),
        ("{min: 1000, max: 2000, distribution: uniform}", 1500.0),
        ("{min: 1, max: 2, nominal: 1.2}", 1.2),
    ],
)
def test_nominal_speed_is_optional_and_defaults_to_the_midpoint(speed: str, nominal: float) -> None:
    """Found by a new-user trial: `nominal`, documented as reported and not used, was required."""
    world = parse_world(ONE_DOOR.replace("SPEED", f"  speed: {speed}").replace("DEADLINE", "deadline: 6"))
    assert world.robot.speed.nominal == nominal and world.robot.speed.distribution == "uniform"


def test_a_nominal_speed_outside_min_max_is_still_refused() -> None:
    from itmp_cli.world import WorldProblems

    with pytest.raises(WorldProblems, match=r"robot.speed.nominal: nominal speed 5 must lie in \[min, max\] = \[1, 2\]"):
        parse_world(ONE_DOOR.replace("SPEED", "  speed: {min: 1, max: 2, nominal: 5}").replace("DEADLINE", ""))
