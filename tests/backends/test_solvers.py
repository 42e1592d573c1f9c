"""The solver registry and the Z3 back end: same optima as the MILP solvers, honest statuses, the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import pulp
import pytest
import z3
from conftest import OPERATOR_CASES, SEED_SPEC, SEED_WORLD, run_itmp
from hypothesis import given, settings
from hypothesis import strategies as st

from itmp_cli.backends import Status, available_solvers, get_backend
from itmp_cli.backends.milp import MilpBackend
from itmp_cli.backends.smt import SmtBackend, status_for
from itmp_cli.errors import InputError, NoPlanError, SolverError
from itmp_cli.model.core import Literal, Model, eq, ge, le
from itmp_cli.model.encoder import Encoding
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import ast, parse_formula

SOLVER_NAMES = ["cbc", "highs", "z3", "cpsat"]


def plan_for(text: str, world, **request) -> dict:
    """The plan as JSON; the solver runs even where the exact-geometry plan would settle the mission."""
    mission = ast.Mission(parse_formula(text), "test.ltl")
    return Planner(mission, world, Request(**{"always_solve": True, **request})).plan().to_json(timing=False)


# ---------------------------------------------------------------- the planner with each solver


@pytest.mark.parametrize("solver", SOLVER_NAMES)
def test_seed_mission_is_optimal_with_every_solver(seed_world, solver: str) -> None:
    plan = plan_for(SEED_SPEC.read_text(), seed_world, solver=solver)
    assert plan["status"] == "optimal" and plan["verified"] is True
    assert plan["objective"]["value"] == 42500.0 and plan["horizon"] == 8
    assert plan["solver"]["name"] == solver


@pytest.mark.parametrize("solver", SOLVER_NAMES)
@pytest.mark.parametrize("mission, expected, horizon", OPERATOR_CASES)
def test_every_solver_finds_the_hand_computed_optimum(
    seed_world, solver: str, mission: str, expected: float, horizon: int
) -> None:
    plan = plan_for(mission, seed_world, solver=solver)
    assert plan["status"] == "optimal" and plan["verified"] is True
    assert plan["objective"]["value"] == pytest.approx(expected, abs=1e-6)
    assert plan["horizon"] == horizon


@pytest.mark.parametrize("solver", SOLVER_NAMES)
def test_a_larger_horizon_asked_to_beat_the_optimum_has_no_plan(seed_world, solver: str) -> None:
    # 42500 is the seed's global optimum: horizon 9 has plans as short, none shorter
    planner = Planner(ast.Mission(parse_formula(SEED_SPEC.read_text())), seed_world, Request(solver=solver, always_solve=True))
    assert planner.attempt(9, beat=42500.0).result.status is Status.CUTOFF
    looser = planner.attempt(9, beat=42600.0).result
    assert looser.status is Status.OPTIMAL and looser.objective == pytest.approx(42500.0)


def test_z3_any_plan_objective_is_feasible_and_verified(seed_world) -> None:
    plan = plan_for(SEED_SPEC.read_text(), seed_world, solver="z3", objective="feasible")
    assert plan["status"] == "feasible" and plan["verified"] is True and plan["optimality"] is None


@pytest.mark.parametrize("solver", SOLVER_NAMES)
def test_infeasible_mission_has_no_plan_with_every_solver(seed_world, solver: str) -> None:
    with pytest.raises(NoPlanError, match="inside obstacle 'wall'"):
        plan_for("F GoTo(0, 2000)", seed_world, solver=solver, max_horizon=3)


def test_z3_tiny_time_limit_gives_a_checked_plan_or_a_solver_error(seed_world) -> None:
    try:
        plan = plan_for(SEED_SPEC.read_text(), seed_world, solver="z3", time_limit=0.001)
    except SolverError as e:
        assert "time limit" in str(e)
        return
    assert plan["verified"] is True
    if plan["status"] == "optimal":  # finished within the limit after all: then it must be the optimum
        assert plan["objective"]["value"] == 42500.0
    else:
        assert plan["status"] == "feasible" and plan["objective"]["value"] >= 42500.0


# ---------------------------------------------------------------- the Z3 back end on its own


@pytest.mark.parametrize(
    "answer, optimise, has_model, status",
    [
        (z3.sat, True, True, Status.OPTIMAL),
        (z3.sat, False, True, Status.FEASIBLE),
        (z3.unsat, True, False, Status.INFEASIBLE),
        (z3.unknown, True, True, Status.FEASIBLE),  # stopped at the limit, holding its best model
        (z3.unknown, True, False, Status.UNKNOWN),
        (z3.unknown, False, False, Status.UNKNOWN),
    ],
)
def test_z3_answers_map_to_statuses(answer, optimise: bool, has_model: bool, status: Status) -> None:
    assert status_for(answer, optimise, has_model) is status


def test_z3_time_limits_never_claim_an_unproven_optimum(seed_world) -> None:
    encoding = Encoding(parse_formula(SEED_SPEC.read_text()), seed_world, 8, [1], formulation="eager")
    encoding.model.minimise(encoding.motion)
    seen = set()
    for limit in (0.001, 0.005, 0.01, 0.02, None):
        result = SmtBackend().solve(encoding.model, time_limit=limit, optimise=True)
        seen.add(result.status)
        assert result.status in (Status.OPTIMAL, Status.FEASIBLE, Status.UNKNOWN)
        if result.status is Status.OPTIMAL:
            assert result.objective == 42500.0
        elif result.status is Status.FEASIBLE:
            assert result.objective >= 42500.0 and result.values
        else:
            assert not result.values and result.message
    assert Status.OPTIMAL in seen  # the run without a limit


def test_z3_keeps_decimal_coefficients_exact() -> None:
    m = Model()
    x, b = m.var("x", -10, 10), m.binary("b")
    m.add(eq(x * 3, 0.3))
    m.implies(Literal(b), ge(x * 0.1 + b * 0.2, 0.21))
    m.minimise(b * -1.0)
    result = SmtBackend().solve(m, time_limit=None, optimise=True)
    assert result.status is Status.OPTIMAL
    assert result.values[x] == 0.1 and result.values[b] == 1.0 and result.objective == -1.0


def test_z3_empty_clause_is_infeasible() -> None:
    m = Model()
    m.binary("b")
    m.clause([])
    assert SmtBackend().solve(m, time_limit=None, optimise=False).status is Status.INFEASIBLE


def test_z3_export_needs_smt2(tmp_path: Path) -> None:
    m = Model()
    m.minimise(m.var("x", 0, 1) + 0.0)
    with pytest.raises(InputError, match=r"\.smt2"):
        SmtBackend().export(m, str(tmp_path / "m.lp"))
    SmtBackend().export(m, str(tmp_path / "m.smt2"))
    assert "(minimize" in (tmp_path / "m.smt2").read_text()


@st.composite
def small_models(draw) -> Model:
    """A few binaries and reals under random rows, implications and clauses, with a random objective.

    Rows over binaries only (integral or not) and mixed rows both occur, so every lowering path runs.
    """
    m = Model()
    binaries = [m.binary(f"b{i}") for i in range(4)]
    reals = [m.var(f"x{i}", -5, 5) for i in range(2)]
    coef = st.sampled_from([-3.0, -1.0, -0.5, 1.0, 2.0, 3.0])

    def expression():
        pool = binaries if draw(st.booleans()) else binaries + reals
        chosen = draw(st.lists(st.sampled_from(pool), min_size=1, max_size=4, unique=True))
        return sum((v * draw(coef) for v in chosen), draw(st.integers(-4, 4)) + 0.0)

    def relation():
        return draw(st.sampled_from([le, ge, eq]))(expression(), 0)

    def literal():
        return Literal(draw(st.sampled_from(binaries)), draw(st.booleans()))

    for _ in range(draw(st.integers(1, 5))):
        kind = draw(st.sampled_from(["row", "implication", "clause"]))
        if kind == "row":
            m.add(relation())
        elif kind == "implication":
            m.implies(literal(), relation())
        else:
            m.clause([literal() for _ in range(draw(st.integers(1, 3)))])
    m.minimise(sum((v * draw(coef) for v in binaries + reals), 0.0))
    return m


@settings(max_examples=60, deadline=None)
@given(small_models())
def test_z3_and_highs_agree_on_random_small_models(model: Model) -> None:
    milp = MilpBackend("highs").solve(model, time_limit=None, optimise=True)
    smt = SmtBackend().solve(model, time_limit=None, optimise=True)
    assert smt.status is milp.status
    if smt.status is Status.OPTIMAL:
        # Z3 is exact; HiGHS meets rows within its feasibility tolerance (1e-7, scaled), so an optimum
        # of -23 may come back as -23.000001: compare relatively, as HiGHS does.
        assert smt.objective == pytest.approx(milp.objective, rel=1e-6, abs=1e-6)


# ---------------------------------------------------------------- the registry


@pytest.mark.parametrize(
    "name, canonical", [("CBC", "cbc"), ("PULP_CBC_CMD", "cbc"), ("HiGHS", "highs"), ("Z3", "z3"), (" z3 ", "z3")]
)
def test_solver_names_are_case_insensitive(name: str, canonical: str) -> None:
    assert get_backend(name).name == canonical


def test_unknown_solver_names_the_available_ones() -> None:
    with pytest.raises(InputError, match=r"'nosuch'; available here: auto, cbc, highs, z3, cpsat"):
        get_backend("nosuch")


def test_other_pulp_solvers_by_class_name_or_alias(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(pulp, "listSolvers", lambda onlyAvailable=False: ["PULP_CBC_CMD", "HiGHS", "GLPK_CMD"])
    assert get_backend("glpk").name == get_backend("glpk_cmd").name == "GLPK_CMD"
    assert [name for name, _ in available_solvers()] == ["cbc", "cpsat", "GLPK_CMD", "highs", "z3"]


def test_a_pulp_solver_by_class_name_solves() -> None:
    """The generic path (``pulp.getSolver``), driven here with PuLP's CBC under its class name."""
    m = Model()
    x, b = m.var("x", 0, 10), m.binary("b")
    m.implies(~Literal(b), ge(x, 4))
    m.minimise(x + b * 3)
    result = MilpBackend("PULP_CBC_CMD").solve(m, time_limit=None, optimise=True)
    assert result.status is Status.OPTIMAL and result.objective == pytest.approx(3.0)


@pytest.mark.skipif("GLPK_CMD" not in pulp.listSolvers(onlyAvailable=True), reason="glpsol is not installed")
def test_glpk_when_installed_plans_the_seed_mission(seed_world) -> None:
    plan = plan_for(SEED_SPEC.read_text(), seed_world, solver="glpk")
    assert plan["status"] == "optimal" and plan["objective"]["value"] == 42500.0 and plan["verified"] is True
    assert plan["solver"]["name"] == "GLPK_CMD"


# ---------------------------------------------------------------- the command line


def test_solvers_command_lists_each_with_a_version() -> None:
    done = run_itmp("solvers")
    assert done.returncode == 0, done.stderr
    header, *rows = done.stdout.splitlines()
    assert header.split() == ["name", "version"]
    names = [row.split()[0] for row in rows]
    assert {"cbc", "highs", "z3"} <= set(names) and names == sorted(names, key=str.lower)
    assert all(len(row.split()) >= 2 for row in rows)


def test_plan_with_z3_prints_json() -> None:
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, "--solver", "z3", "--format", "json")
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)
    assert data["solver"]["name"] == "z3" and data["status"] == "optimal" and data["verified"] is True


def test_bad_solver_name_exits_2_with_the_list(tmp_path: Path) -> None:
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, "--solver", "nosuch")
    assert done.returncode == 2 and done.stdout == ""
    assert "nosuch" in done.stderr and all(name in done.stderr for name in SOLVER_NAMES)


def test_export_smt2_with_z3(tmp_path: Path) -> None:
    spec = tmp_path / "m.ltl"
    spec.write_text("F GoTo(dock)")
    done = run_itmp("plan", spec, SEED_WORLD, "--solver", "z3", "--export-model", "m.smt2", "-q", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    text = (tmp_path / "m.smt2").read_text()
    assert "(declare-fun" in text or "(declare-const" in text


@pytest.mark.parametrize("solver, file, wanted", [("z3", "m.lp", ".smt2"), ("cbc", "m.smt2", ".lp or .mps")])
def test_export_suffix_must_suit_the_solver(tmp_path: Path, solver: str, file: str, wanted: str) -> None:
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, "--solver", solver, "--export-model", file, cwd=tmp_path)
    assert done.returncode == 2 and f"needs a {wanted} file name" in done.stderr
    assert not (tmp_path / file).exists()


def _outcome(mission: str, world, solver: str, **request) -> tuple[str, float | None]:
    from itmp_cli.errors import NoPlanError
    from itmp_cli.planning.planner import Planner, Request
    from itmp_cli.spec import ast

    try:
        plan = Planner(ast.Mission(parse_formula(mission)), world, Request(solver=solver, always_solve=True, **request)).plan()
    except NoPlanError:
        return ("no plan", None)
    return (plan.status, round(plan.objective_value, 3))


def test_lazy_obstacles_give_every_solver_the_same_answer() -> None:
    # Regression: obstacles were once added only when a plan ran into them, then held to the side
    # rule at every step, so "no plan" depended on which solver's path had been taken.
    from itmp_cli.world import World

    world = World.model_validate(
        {
            "workspace": {"x": [0, 20], "y": [0, 20]},
            "robot": {"start": [0, 0], "size": 1},
            "obstacles": [{"name": "A", "x": [1.5, 2.5], "y": [4.5, 8.5]}],
        }
    )
    mission = "F (x + y >= 20 & x >= 5 & x <= 10)"
    for horizon in (1, 2):
        answers = {
            _outcome(mission, world, s, horizon=horizon, formulation=f)
            for s in ("cbc", "highs", "z3")
            for f in ("tight", "eager")
        }
        assert len(answers) == 1, answers


@pytest.mark.parametrize("name", ["a|b", "a\\b", "a\x00b", "a b\n(c)", "x_y"])
def test_any_obstacle_name_lowers_to_z3(name: str) -> None:
    from itmp_cli.world import World

    world = World.model_validate(
        {
            "workspace": {"x": [0, 20], "y": [0, 20]},
            "robot": {"start": [0, 0], "size": 1},
            "obstacles": [{"name": name, "x": [5, 6], "y": [0, 15]}, {"name": "x|y", "x": [10, 11], "y": [5, 20]}],
            "locations": {"goal": [18, 2]},
        }
    )
    answers = {_outcome("F GoTo(goal)", world, s, formulation="eager") for s in ("cbc", "z3")}
    assert answers == {("optimal", 47.0)}, answers


def test_a_tie_at_a_larger_horizon_keeps_the_smaller_one() -> None:
    # Regression: HiGHS met the cutoff "better than 94" within its tolerance, 1e-4 inside an obstacle,
    # and the search took horizon 5 for a plan no shorter than horizon 4's.
    from itmp_cli.world import World

    world = World.model_validate(
        {
            "workspace": {"x": [0, 100], "y": [0, 100]},
            "robot": {"start": [49, 23], "size": 2},
            "obstacles": [{"name": "o0", "x": [10, 34], "y": [35, 69]}, {"name": "o1", "x": [59, 93], "y": [78, 111]}],
        }
    )
    plan = plan_for("F (GoTo(42, 51) & F GoTo(7, 41))", world, solver="highs")
    assert plan["objective"]["value"] == pytest.approx(94.0) and plan["horizon"] == 4


def test_obstacle_names_that_pulp_would_merge_stay_apart() -> None:
    from itmp_cli.world import World

    world = World.model_validate(
        {
            "workspace": {"x": [0, 20], "y": [0, 20]},
            "robot": {"start": [0, 0], "size": 1},
            "obstacles": [{"name": "w_1", "x": [5, 6], "y": [0, 15]}, {"name": "w-1", "x": [10, 11], "y": [5, 20]}],
            "locations": {"goal": [18, 2]},
        }
    )
    answers = {_outcome("F GoTo(goal)", world, s, formulation="eager") for s in ("cbc", "highs", "z3", "cpsat")}
    # over the first wall (y up to 15.5), down under the second (to 4.5), then to the goal: 18 + 15.5 + 11 + 2.5
    assert answers == {("optimal", 47.0)}, answers
