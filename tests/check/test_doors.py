"""Doors, uncertain speed and deadlines (issue 16): the world's rules, the planner's choices on the slides'
three-door example, the exact chance against the checker, and the Monte Carlo estimate against it."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from conftest import run_itmp

from itmp_cli.check.chance import as_planned, crossings, with_fallbacks
from itmp_cli.check.simulate import simulate
from itmp_cli.check.verify import verify_plan
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import load_formula
from itmp_cli.world import WorldProblems, parse_world

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "specs" / "probabilistic" / "mission.ltl"
WORLD = ROOT / "specs" / "probabilistic" / "world.yaml"
MISSION = load_formula(SPEC)


def _world(text: str = WORLD.read_text()):
    return parse_world(text, "w.yaml")


def _plan(world, **request) -> dict:
    return Planner(MISSION, world, Request(**request)).plan().to_json(timing=False)


def _points(plan: dict) -> list[tuple[float, float]]:
    return [(w["x"], w["y"]) for w in plan["waypoints"]]


def _continuations(plan: dict) -> dict:
    return {
        c["door"]: None if c["plan"] == "none" else [(w["x"], w["y"]) for w in c["plan"]]
        for c in plan["success"]["contingencies"]
    }


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        ("p_open: 0.2}", "p_open: 0}"),
        ("p_open: 0.2}", "p_open: 1.5}"),
        ("distribution: uniform", "distribution: normal"),
        ("min: 2000", "min: 8000"),
    ],
)
def test_bad_doors_and_speeds_are_refused_at_their_line(edit: str, message: str) -> None:
    text = WORLD.read_text().replace(edit, message)
    with pytest.raises(WorldProblems) as info:
        _world(text)
    assert str(info.value).startswith("w.yaml:")
    assert ("normal' is not supported" in str(info.value)) == ("normal" in message)


def test_a_deadline_needs_a_speed() -> None:
    text = WORLD.read_text().replace("  speed: {min: 2000, nominal: 5000, max: 7000, distribution: uniform}", "")
    with pytest.raises(WorldProblems, match="a deadline needs the robot's speed"):
        _world(text)


def test_shortest_plan_crosses_door1_and_reports_its_exact_chance_and_fallback() -> None:
    plan = _plan(_world())
    success = plan["success"]
    assert [d["name"] for d in success["doors"]] == ["door1"]
    assert success["probability"] == pytest.approx(0.2)
    (contingency,) = success["contingencies"]
    assert contingency["door"] == "door1" and contingency["plan"] != "none"
    # the fallback avoids door1 and goes through another door, open 80 %
    fallback = [(w["x"], w["y"]) for w in contingency["plan"]]
    assert "door1" not in {c.door for c in crossings(_world(), fallback)}
    assert success["with_fallbacks"] == pytest.approx(0.2 + 0.8 * contingency["probability"])
    assert not verify_plan(MISSION.formula, _world(), plan)


def test_success_objective_takes_the_door_free_way_and_meets_the_chance_constraint() -> None:
    world = _world()
    best = _plan(world, objective="success")
    assert best["success"]["doors"] == []
    # the deadline part of the door-free way is P(v >= L/T), uniform on [2000, 7000]
    length = best["success"]["deadline"]["length"]
    assert best["success"]["probability"] == pytest.approx((7000 - length / 18) / 5000, abs=1e-6)
    assert best["success"]["probability"] > 0.8  # better than any way through door2 or door3
    constrained = _plan(world, min_success=0.9)
    assert constrained["success"]["probability"] >= 0.9
    assert constrained["success"]["probability"] == pytest.approx(best["success"]["probability"], abs=1e-6)
    assert not verify_plan(MISSION.formula, world, constrained)


def test_without_a_deadline_success_is_the_door_free_way_and_one() -> None:
    world = _world(WORLD.read_text().replace("deadline: 18 ", "# "))
    best = _plan(world, objective="success")
    assert best["success"]["probability"] == 1.0 and best["objective"]["values"]["success"] == 1.0


def test_the_checker_refuses_a_wrong_chance() -> None:
    world = _world()
    plan = _plan(world)
    plan["success"]["probability"] = 0.5
    assert any(v.kind == "success" for v in verify_plan(MISSION.formula, world, plan))
    plan["success"]["probability"] = 0.2
    plan["success"]["doors"] = []
    assert any("crosses doors none" in v.message for v in verify_plan(MISSION.formula, world, plan))


def test_a_door_crossed_twice_counts_once() -> None:
    world = _world()
    there_and_back = [(1000.0, 2000.0), (8000.0, 2000.0), (1000.0, 2000.0)]
    assert as_planned(world, there_and_back)["probability"] == pytest.approx(0.2)


@pytest.mark.parametrize(
    ("deadline", "objective"),
    [("deadline: 18 ", "manhattan"), ("deadline: 12 ", "manhattan"), ("deadline: 18 ", "success"), ("# ", "manhattan")],
)
def test_simulation_agrees_with_the_analytic_chance(deadline: str, objective: str) -> None:
    world = _world(WORLD.read_text().replace("deadline: 18 ", deadline))
    plan = _plan(world, objective=objective)
    points, continuations = _points(plan), _continuations(plan)
    done, planned = simulate(world, points, continuations, 100000, seed=7)
    for estimate, exact in ((done, with_fallbacks(world, points, continuations)), (planned, plan["success"]["probability"])):
        lo, hi = estimate.interval()
        assert lo <= exact <= hi, (estimate.rate, exact)
    again, _ = simulate(world, points, continuations, 100000, seed=7)
    assert again == done


def test_wilson_interval_is_inside_zero_one() -> None:
    from itmp_cli.check.simulate import Estimate

    lo, hi = Estimate(0, 100).interval()
    assert lo == pytest.approx(0.0, abs=1e-12) and 0 < hi < 0.05
    lo, hi = Estimate(50, 100).interval()
    assert lo == pytest.approx(0.4038, abs=1e-3) and hi == pytest.approx(0.5962, abs=1e-3)
    assert not math.isnan(Estimate(100, 100).interval()[0])


def test_cli_plan_json_and_simulate(tmp_path: Path) -> None:
    out = tmp_path / "plan.json"
    result = run_itmp("plan", str(SPEC), str(WORLD), "--format", "json", "-o", str(out), "--no-timing")
    assert result.returncode == 0, result.stderr
    assert json.loads(out.read_text())["success"]["probability"] == pytest.approx(0.2)
    result = run_itmp("simulate", str(SPEC), str(WORLD), str(out), "-n", "20000", "--seed", "1")
    assert result.returncode == 0, result.stderr
    assert "as planned" in result.stdout and "(inside)" in result.stdout


def test_cli_bad_min_success_is_an_input_error() -> None:
    result = run_itmp("plan", str(SPEC), str(WORLD), "--min-success", "1.5")
    assert result.returncode == 2
    assert "--min-success is a probability" in result.stderr


TWO_DOORS = """\
workspace: {x: [0, 10000], y: [0, 10000]}
robot:
  start: [1000, 2500]
  size: 200
  speed: {min: 1000, nominal: 2000, max: 3000, distribution: uniform}
locations: {goal: [9000, 2500]}
deadline: 10
obstacles:
  - {name: w1, x: [4900, 5100], y: [0, 2000]}
  - {name: w2, x: [4900, 5100], y: [3000, 7000]}
  - {name: w3, x: [4900, 5100], y: [8000, 10000]}
doors:
  - {name: A, x: [4900, 5100], y: [2000, 3000], p_open: 0.5}
  - {name: B, x: [4900, 5100], y: [7000, 8000], p_open: 0.9}
"""
"""Two doors side by side in one wall (found by a new-user trial): A on the straight way, B round by the north."""


def _two_doors(**request) -> dict:
    from itmp_cli.spec import parse_formula
    from itmp_cli.spec.ast import Mission

    world = parse_world(TWO_DOORS)
    return Planner(Mission(parse_formula("F GoTo(goal)")), world, Request(**request)).plan().to_json(timing=False)


def test_the_likeliest_plan_is_found_past_a_plateau() -> None:
    """Through A: 0.5 at horizons 1 and 2; through B: 0.9 × (3000 − 1720)/2000 = 0.576, which needs 3 steps."""
    plan = _two_doors(objective="success")
    assert plan["success"]["probability"] == pytest.approx(0.576)


def test_a_fallback_continues_the_plan_it_replaces() -> None:
    """B seen closed at k=1: back down and through A. The fallback starts where the plan is, never elsewhere,
    and its chance is the exact one: 0.576 + 0.1 × 0.5 × (3000 − 1720)/2000 = 0.608 with it."""
    plan = _two_doors(min_success=0.55)
    (contingency,) = plan["success"]["contingencies"]
    start = plan["waypoints"][contingency["from_k"]]
    assert (contingency["plan"][0]["x"], contingency["plan"][0]["y"]) == (start["x"], start["y"])
    assert plan["success"]["with_fallbacks"] == pytest.approx(0.608)
    world = parse_world(TWO_DOORS).with_doors_closed({"B"}, set())
    continued = plan["waypoints"][: contingency["from_k"]] + contingency["plan"]
    from itmp_cli.spec import parse_formula

    trace = {"horizon": len(continued) - 1, "objective": {"kind": "feasible", "value": 0.0}, "waypoints": continued}
    assert verify_plan(parse_formula("F GoTo(goal)"), world, trace) == []  # the fallback is a plan with B closed


def test_the_chance_needs_doors_or_a_deadline() -> None:
    from itmp_cli.errors import InputError
    from itmp_cli.spec import parse_formula
    from itmp_cli.spec.ast import Mission

    world = parse_world("workspace: {x: [0, 10], y: [0, 10]}\nrobot: {start: [1, 1], size: 1}\n")
    with pytest.raises(InputError, match="need doors or a deadline"):
        Planner(Mission(parse_formula("F GoHome")), world, Request(objective="success"))


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (lambda s: s.update(with_fallbacks=0.99), "with its fallbacks the plan succeeds 0.608, not 0.99"),
        (lambda s: s["contingencies"][0].update(probability=1.0), "the fallback for a closed B succeeds 0.32, not 1.0"),
        (lambda s: s["deadline"].update(probability=0.5), "success.deadline.probability is 0.5 but it is met 0.64"),
        (
            lambda s: s["contingencies"][0]["plan"][1].update(x=9000.0, y=7100.0),  # straight through the closed B
            "the fallback for a closed B is no plan with B closed",
        ),
    ],
)
def test_the_checker_judges_the_fallbacks_too(edit, fragment: str) -> None:
    """Found by a new-user trial: every number of `success` and every fallback plan is the checker's to judge."""
    from itmp_cli.spec import parse_formula

    plan = _two_doors(min_success=0.55)
    world = parse_world(TWO_DOORS)
    assert verify_plan(parse_formula("F GoTo(goal)"), world, plan) == []
    edit(plan["success"])
    messages = [v.message for v in verify_plan(parse_formula("F GoTo(goal)"), world, plan)]
    assert any(fragment in m for m in messages), messages


def test_min_success_above_every_plan_stops_before_any_solve() -> None:
    """No plan of the three-door world succeeds more often than 90.22 % (the door-free way, 44800 long):
    asking for 91 % is "no plan" at once, with the reason, instead of a search through every horizon."""
    result = run_itmp("plan", str(SPEC), str(WORLD), "--min-success", "0.91")
    assert result.returncode == 1, result.stderr
    assert "no plan meets --min-success 0.91: no plan succeeds more often than 90.22%" in result.stderr
    assert "through no door, deadline 18 s met at most 90.22% (length at least 44800)" in result.stderr
    assert result.stdout == ""


@pytest.mark.parametrize("horizon", [1, 2, 3, 4])
def test_no_plan_of_any_horizon_beats_the_chance_ceiling(horizon: int) -> None:
    """The ceiling against the solver: the likeliest plan of each fixed horizon is at most as likely, and the
    best of them reaches it (through A at horizons 1 and 2, through B from 3 on)."""
    from itmp_cli.planning.prior import chance_ceiling
    from itmp_cli.spec import parse_formula
    from itmp_cli.spec.ast import Mission

    ceiling = chance_ceiling(Mission(parse_formula("F GoTo(goal)")), parse_world(TWO_DOORS))
    assert ceiling.chance == pytest.approx(0.576) and ceiling.floor(ceiling.chance) == pytest.approx(17200)
    plan = _two_doors(objective="success", horizon=horizon)
    assert plan["success"]["probability"] <= ceiling.chance + 1e-6
    assert plan["success"]["probability"] == pytest.approx(0.5 if horizon < 3 else 0.576)


def test_the_likeliest_plan_is_global_when_it_reaches_the_ceiling() -> None:
    plan = _two_doors(objective="success")
    assert (plan["status"], plan["optimality"]) == ("optimal", "global")
    below = _two_doors(objective="success", horizon=2)
    assert below["optimality"] == "horizon"
