"""The rule of ``--solver auto`` (``backends.choose``): CP-SAT for exact integer models, Z3 for the models it
declines whose coefficients are short decimals (slanted polygon edges, relations over several coordinates),
HiGHS for those with longer numbers (Euclidean cuts, the chance tangents). It looks at the model only."""

from __future__ import annotations

import pytest
from conftest import ROOT, SEED_SPEC

from itmp_cli.backends import AUTO_CHOICES, Result, Status, choose
from itmp_cli.backends.smt import SmtBackend
from itmp_cli.model.encoder import Encoding
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import ast, parse_formula
from itmp_cli.world import World, load_world

DIAMOND = World.model_validate(
    {
        "workspace": {"x": [0, 10000], "y": [0, 6000]},
        "robot": {"start": [1000, 3000], "size": 600},
        "obstacles": [{"name": "diamond", "polygon": [[5000, 1000], [7000, 3000], [5000, 5000], [3000, 3000]]}],
        "locations": {"goal": [9500, 3000]},
    }
)
"""A diamond between the start and the goal: every edge slanted."""


def _model(text: str, world: World, horizon: int, euclidean: bool = False) -> Encoding:
    """The mission's model with every obstacle in it, minimising the Manhattan or the Euclidean length."""
    formula = parse_formula(text)
    enc = Encoding(formula, world, horizon, sorted(ast.Mission(formula, "test.ltl").objects()))
    for name in enc.obstacles:
        enc.add_obstacle(name)
    enc.model.minimise(enc.euclidean_lengths(8) if euclidean else enc.motion)
    return enc


def test_an_exact_integer_model_goes_to_cpsat(seed_world) -> None:
    assert choose(_model(SEED_SPEC.read_text(), seed_world, 8).model) == ("cpsat", "an exact integer model")


@pytest.mark.parametrize(
    "text, world",
    [("F GoTo(goal)", DIAMOND), ("(PickUp[1] U DropOff[1, dock] U GoHome) & G (x + y <= 6800)", None)],
    ids=["slanted-polygon", "relation-over-two-coordinates"],
)
def test_a_model_cpsat_declines_with_short_decimals_goes_to_z3(seed_world, text: str, world: World | None) -> None:
    name, why = choose(_model(text, world or seed_world, 4).model)
    assert name == "z3"
    assert why.startswith("CP-SAT declines the model: ") and "every coefficient is a short decimal" in why


@pytest.mark.parametrize("world", [DIAMOND, None], ids=["slanted-polygon", "rectangles"])
def test_a_euclidean_objective_goes_to_highs(seed_world, world: World | None) -> None:
    """The cuts' cosines are no short decimals, whatever the obstacles."""
    name, why = choose(_model("F GoTo(goal)" if world else "F GoTo(dock)", world or seed_world, 3, euclidean=True).model)
    assert name == "highs"
    assert (
        "CP-SAT declines the model: " in why and "the coefficient 0.7071067811865476 of x_0 has more than 6 decimal places" in why
    )


def test_the_chance_of_success_goes_to_highs() -> None:
    """The doors' log-chances and the deadline's tangents are no short decimals (docs/encoding.md, "Solvers")."""
    world = load_world(ROOT / "specs" / "probabilistic" / "world.yaml")
    enc = Encoding(parse_formula((ROOT / "specs" / "probabilistic" / "mission.ltl").read_text()), world, 9, [1], chance=True)
    assert enc.chance is not None
    enc.model.minimise(enc.chance.log_success * -1.0)
    assert choose(enc.model)[0] == "highs"


def test_the_planner_plans_round_a_polygon_with_z3_and_the_plan_is_checked() -> None:
    seen: list[str] = []
    plan = Planner(ast.Mission(parse_formula("F GoTo(goal)")), DIAMOND, Request(always_solve=True), seen.append).plan()
    assert (plan.solver, plan.chosen_by, plan.verified) == ("z3", "auto", True)
    assert any(line.startswith("solver: z3 (auto: CP-SAT declines the model: ") for line in seen)


def test_auto_turns_to_highs_when_z3_fails(monkeypatch) -> None:
    seen: list[str] = []
    monkeypatch.setattr(SmtBackend, "solve", lambda self, model, **_: Result(Status.ERROR, message="a test failure"))
    plan = Planner(ast.Mission(parse_formula("F GoTo(goal)")), DIAMOND, Request(always_solve=True), seen.append).plan()
    assert plan.status == "optimal" and plan.solver == "highs" and plan.verified
    assert any("z3 failed (a test failure); trying highs" in line for line in seen)
    assert AUTO_CHOICES[-1] == "highs"
