"""The chance ceiling in the search (planning/prior.chance_ceiling): a likelier plan that needs more steps
than the search's patience is still found, a chance constraint gives its own length bound, and a
constraint above the ceiling by any amount is refused before any solve."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import run_itmp

from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import parse_formula
from itmp_cli.spec.ast import Mission
from itmp_cli.world import parse_world

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "specs" / "probabilistic" / "mission.ltl"
WORLD = ROOT / "specs" / "probabilistic" / "world.yaml"

FAR_DOOR = """\
workspace: {x: [0, 10000], y: [0, 8000]}
robot:
  start: [1000, 2000]
  size: 400
  speed: {min: 1000, nominal: 1500, max: 2000, distribution: uniform}
objects:
  - {id: 1, position: [9000, 2000], approach: [0]}
locations: {dock: [1000, 3000]}
deadline: 30
obstacles:
  - {name: w1, x: [4900, 5100], y: [0, 1500]}
  - {name: w2, x: [4900, 5100], y: [2500, 5500]}
  - {name: w3, x: [4900, 5100], y: [6500, 8000]}
doors:
  - {name: d1, x: [4900, 5100], y: [1500, 2500], p_open: 0.5}
  - {name: d2, x: [4900, 5100], y: [5500, 6500], p_open: 0.9}
"""
"""Found by a new-user trial: through d1 (50 %) at horizon 6, then two horizons with nothing better, and
only at horizon 9 the way through d2: 0.9 × (2000 − 30800/30)/1000 = 0.876."""


def test_the_search_goes_past_its_patience_while_below_the_ceiling() -> None:
    mission = Mission(parse_formula("PickUp[1] U DropOff[1, dock] U GoHome"))
    plan = Planner(mission, parse_world(FAR_DOOR), Request(objective="success")).plan().to_json(timing=False)
    assert plan["success"]["probability"] == pytest.approx(0.876)
    assert (plan["status"], plan["optimality"], plan["horizon"]) == ("optimal", "global", 9)


def test_a_chance_constraint_bounds_the_length_by_the_doors_it_allows() -> None:
    """At 90 % only the door-free way is allowed (door2 and door3 give at most 80 %): at least 44800 long,
    which the plan meets, so it is global."""
    mission = Mission(parse_formula(SPEC.read_text()))
    planner = Planner(mission, parse_world(WORLD.read_text()), Request(min_success=0.9))
    plan = planner.plan()
    assert planner.prior.bound == pytest.approx(44800)
    assert (plan.objective_value, plan.optimality) == (pytest.approx(44800), "global")


def test_a_chance_constraint_a_hair_above_the_ceiling_is_refused_at_once() -> None:
    """The best chance is 0.90222…: 0.902223 is above it, and the message shows enough decimals to see it."""
    result = run_itmp("plan", str(SPEC), str(WORLD), "--min-success", "0.902223")
    assert result.returncode == 1
    assert "no plan meets --min-success 0.902223: no plan succeeds more often than 90.2222%" in result.stderr
