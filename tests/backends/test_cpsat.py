"""The CP-SAT back end: same optima as HiGHS and Z3 on grid-exact models, honest declines, reproducible answers."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from conftest import SEED_SPEC
from google.protobuf import text_format
from hypothesis import given, settings
from hypothesis import strategies as st
from ortools.sat import cp_model_pb2
from ortools.sat.python import cp_model

from itmp_cli.backends import Result, Status, available_solvers, get_backend
from itmp_cli.backends.base import Watch
from itmp_cli.backends.cpsat import CpSatBackend
from itmp_cli.errors import InputError
from itmp_cli.model.core import Implication, LinExpr, Literal, Model, eq, ge, le
from itmp_cli.model.encoder import Encoding
from itmp_cli.spec import ast, parse_formula
from itmp_cli.world import World

CPSAT = CpSatBackend()

PICKDROP_MISSION = "PickUp[1] U DropOff[1, t1] U PickUp[2] U DropOff[2, t2] U GoHome"
PICKDROP_WORLD = {
    "workspace": {"x": [0, 10000], "y": [0, 10000]},
    "robot": {"start": [1000, 1000], "heading": 0, "size": 400},
    "obstacles": [
        {"name": "shelf_a", "x": [3000, 4000], "y": [2000, 6000]},
        {"name": "shelf_b", "x": [6000, 7000], "y": [4000, 8000]},
    ],
    "objects": [{"id": 1, "position": [8400, 9300]}, {"id": 2, "position": [6800, 9400]}],
    "locations": {"t1": [1900, 5300], "t2": [4000, 9200]},
}
"""The bench's pickdrop-2 instance, written out: two objects, two shelves."""
PICKDROP3_MISSION = "PickUp[1] U DropOff[1, t1] U PickUp[2] U DropOff[2, t2] U PickUp[3] U DropOff[3, t3] U GoHome"
PICKDROP3_WORLD = {
    **PICKDROP_WORLD,
    "objects": [{"id": 1, "position": [3100, 1000]}, {"id": 2, "position": [4000, 7900]}, {"id": 3, "position": [1000, 5000]}],
    "locations": {"t1": [8900, 8500], "t2": [1700, 7100], "t3": [9400, 9100]},
}
"""pickdrop-3: at horizon 20 CP-SAT needs about 0.4 s here, so a limit of 0.2 s usually stops it with a plan."""


def encoded(text: str, world: World, horizon: int) -> Encoding:
    """The mission's model with every obstacle in it and the Manhattan length as objective."""
    formula = parse_formula(text)
    enc = Encoding(formula, world, horizon, sorted(ast.Mission(formula, "test.ltl").objects()))
    for name in enc.obstacles:
        enc.add_obstacle(name)
    enc.model.minimise(enc.motion)
    return enc


@pytest.fixture(scope="module")
def seed_model(seed_world) -> Encoding:
    return encoded(SEED_SPEC.read_text(), seed_world, 8)


@pytest.fixture(scope="module")
def pickdrop_model() -> Encoding:
    return encoded(PICKDROP_MISSION, World.model_validate(PICKDROP_WORLD), 13)


# ---------------------------------------------------------------- random network models


HALVES = st.integers(-8, 8).map(lambda n: n / 2)


@st.composite
def network_models(draw) -> Model:
    """Models for which ``grid_exact`` is honest: with the binaries fixed, a difference system on halves.

    Continuous parts are one variable or a difference of two, times a multiple the lowering must
    divide out; binaries, constants and bounds are halves. The objective weighs |x_i - x_j|
    auxiliaries with nonnegative weights, and binaries with any sign.
    """
    m = Model(grid_exact=True)
    binaries = [m.binary(f"z{i}") for i in range(3)]
    xs = []
    for i in range(3):
        lo = draw(st.integers(-10, 4)) / 2
        xs.append(m.var(f"x{i}", lo, lo + draw(st.integers(0, 12)) / 2))

    def expression() -> LinExpr:
        shape = draw(st.sampled_from(["one", "difference", "binaries"]))
        if shape == "one":
            expr = LinExpr.of(draw(st.sampled_from(xs)))
        elif shape == "difference":
            a, b = draw(st.lists(st.sampled_from(xs), min_size=2, max_size=2, unique=True))
            expr = a - b
        else:
            expr = LinExpr()
        expr = expr * draw(st.sampled_from([1.0, -1.0, 2.0, 0.5]))
        for z in draw(st.lists(st.sampled_from(binaries), max_size=2, unique=True)):
            expr = expr + z * draw(HALVES)
        return expr + draw(HALVES)

    def relation():
        return draw(st.sampled_from([le, ge, le, ge, eq]))(expression(), 0)

    def literal() -> Literal:
        return Literal(draw(st.sampled_from(binaries)), draw(st.booleans()))

    for _ in range(draw(st.integers(1, 6))):
        kind = draw(st.sampled_from(["row", "implication", "implication", "implication", "clause"]))
        if kind == "row":
            m.add(relation())
        elif kind == "implication":
            m.implies(literal(), relation())
        else:
            m.clause([literal() for _ in range(draw(st.integers(1, 2)))])
    objective = LinExpr()
    for k in range(draw(st.integers(1, 3))):
        a, b = draw(st.lists(st.sampled_from(xs), min_size=2, max_size=2, unique=True))
        d = m.var(f"d{k}", 0, 20)
        m.add(ge(d, a - b))
        m.add(ge(d, b - a))
        objective = objective + d * draw(st.sampled_from([0.0, 0.5, 1.0, 3.0]))
    for z in binaries:
        objective = objective + z * draw(HALVES)
    m.minimise(objective)
    return m


@settings(max_examples=100, deadline=None)
@given(network_models())
def test_cpsat_agrees_with_highs_and_z3_on_random_network_models(model: Model) -> None:
    assert CPSAT.decline_reason(model) is None
    ours = CPSAT.solve(model, time_limit=None, optimise=True)
    for other in (get_backend("highs"), get_backend("z3")):
        theirs = other.solve(model, time_limit=None, optimise=True)
        assert ours.status is theirs.status, other.name
        if ours.status is Status.OPTIMAL:
            # Z3 is exact like CP-SAT; HiGHS works in floating point and may settle a binary within its
            # integrality tolerance (1e-6), which a big-M of 20 turns into an objective off by about 1e-5.
            slack = 1e-9 if other.name == "z3" else 1e-4
            assert ours.objective == pytest.approx(theirs.objective, rel=1e-6, abs=slack), other.name
    if ours.status.has_plan:
        assert model.satisfied_by(ours.values)


def test_numbers_of_a_multiple_row_land_on_the_grid() -> None:
    """``3x >= 1.5`` is ``x >= 0.5``: the grid needs tenths, although 3 and 1.5 alone would fit a finer scale."""
    m = Model(grid_exact=True)
    x, y = m.var("x", 0, 10), m.var("y", 0, 10)
    m.add(ge(x * 3, 1.5))
    m.add(ge(y, 0.05))  # a constant in hundredths, not a multiple of anything
    m.minimise(x + y)
    result = CPSAT.solve(m, time_limit=None, optimise=True)
    assert result.status is Status.OPTIMAL
    assert result.values[x] == 0.5 and result.values[y] == 0.05 and result.objective == pytest.approx(0.55)


def test_decimal_coefficients_and_an_implication_are_exact() -> None:
    m = Model(grid_exact=True)
    x, b = m.var("x", -10, 10), m.binary("b")
    m.add(eq(x * 3, 0.3))
    m.implies(Literal(b), ge(x * 0.1 + b * 0.2, 0.21))
    m.minimise(b * -1.0)
    result = CPSAT.solve(m, time_limit=None, optimise=True)
    assert result.status is Status.OPTIMAL
    assert result.values == {x: 0.1, b: 1.0} and result.objective == -1.0


def test_empty_clause_and_false_constant_row_are_infeasible() -> None:
    m = Model()
    m.binary("b")
    m.clause([])
    assert CPSAT.solve(m, time_limit=None, optimise=False).status is Status.INFEASIBLE
    m = Model()
    b = m.binary("b")
    m.constraints.append(le(LinExpr.of(1.0), 0))  # no terms: decided while lowering
    assert CPSAT.solve(m, time_limit=None, optimise=False).status is Status.INFEASIBLE
    m.constraints.clear()
    m.implications.append(Implication(Literal(b), le(LinExpr.of(1.0), 0)))  # likewise, under a literal
    m.minimise(b * -1.0)
    result = CPSAT.solve(m, time_limit=None, optimise=True)
    assert result.status is Status.OPTIMAL and result.values[b] == 0.0  # the literal must be false


def test_without_an_objective_any_plan_is_feasible() -> None:
    m = Model()
    a, b = m.binary("a"), m.binary("b")
    m.clause([Literal(a), Literal(b)])
    m.minimise(a + b)
    result = CPSAT.solve(m, time_limit=None, optimise=False)
    assert result.status is Status.FEASIBLE and m.satisfied_by(result.values)
    assert result.objective == result.values[a] + result.values[b]


# ---------------------------------------------------------------- models from the encoder


def test_seed_mission_has_the_hand_computed_optimum(seed_model: Encoding) -> None:
    model = seed_model.model
    assert model.grid_exact and CPSAT.decline_reason(model) is None
    ours = CPSAT.solve(model, time_limit=None, optimise=True)
    theirs = get_backend("highs").solve(model, time_limit=None, optimise=True)
    assert ours.status is theirs.status is Status.OPTIMAL
    assert ours.objective == theirs.objective == 42500.0
    assert model.satisfied_by(ours.values) and seed_model.collisions(ours.values) == []


def test_two_object_pick_and_drop_matches_highs(pickdrop_model: Encoding) -> None:
    model = pickdrop_model.model
    ours = CPSAT.solve(model, time_limit=None, optimise=True)
    theirs = get_backend("highs").solve(model, time_limit=None, optimise=True)
    assert ours.status is theirs.status is Status.OPTIMAL
    assert ours.objective == pytest.approx(theirs.objective, rel=1e-9) == 48200.0
    assert model.satisfied_by(ours.values) and pickdrop_model.collisions(ours.values) == []


def test_same_model_same_values(seed_model: Encoding) -> None:
    first = CPSAT.solve(seed_model.model, time_limit=None, optimise=True)
    second = CpSatBackend().solve(seed_model.model, time_limit=None, optimise=True)
    assert first.values == second.values


def test_a_start_is_only_a_hint(seed_model: Encoding) -> None:
    model = seed_model.model
    assert model.start is None
    best = CPSAT.solve(model, time_limit=None, optimise=True).values
    worse = CPSAT.solve(model, time_limit=None, optimise=False).values  # a plan, not the shortest
    broken = {v: v.hi + 7.3 for v in model.variables}  # infeasible, outside the bounds and off the grid
    try:
        for start in (best, worse, broken):
            model.start = dict(start)
            hinted = CPSAT.solve(model, time_limit=None, optimise=True)
            assert hinted.status is Status.OPTIMAL and hinted.objective == 42500.0
    finally:
        model.start = None


@pytest.mark.parametrize(
    "mission, world, horizon, optimum, limit",
    [
        (PICKDROP_MISSION, PICKDROP_WORLD, 13, 48200.0, 0.0),
        (PICKDROP_MISSION, PICKDROP_WORLD, 13, 48200.0, 0.005),
        (PICKDROP3_MISSION, PICKDROP3_WORLD, 20, 54600.0, 0.2),
    ],
    ids=["pickdrop-2 in 0 s", "pickdrop-2 in 5 ms", "pickdrop-3 in 0.2 s"],
)
def test_a_time_limit_never_claims_an_unproven_optimum(
    mission: str, world: dict, horizon: int, optimum: float, limit: float
) -> None:
    """Whatever the machine's speed: an optimum only if it is the optimum, a plan only if it is one."""
    model = encoded(mission, World.model_validate(world), horizon).model
    result = CPSAT.solve(model, time_limit=limit, optimise=True)
    assert result.status in (Status.OPTIMAL, Status.FEASIBLE, Status.UNKNOWN)
    if result.status is Status.OPTIMAL:
        assert result.objective == optimum
    elif result.status is Status.FEASIBLE:
        assert result.objective >= optimum and model.satisfied_by(result.values)
    else:
        assert not result.values and "time limit" in result.message


# ---------------------------------------------------------------- declines


def test_a_model_without_the_grid_claim_is_declined() -> None:
    m = Model()  # grid_exact defaults to False: a generic model claims nothing
    x = m.var("x", 0, 10)
    m.add(ge(x, 1))
    m.minimise(x + 0.0)
    reason = CPSAT.decline_reason(m)
    assert reason is not None and "does not claim that an integer grid holds its optimum" in reason
    result = CPSAT.solve(m, time_limit=None, optimise=True)
    assert result.status is Status.ERROR and reason in result.message and not result.values


def test_binaries_alone_need_no_grid_claim() -> None:
    m = Model()
    a, b, fixed = m.binary("a"), m.binary("b"), m.var("one", 1, 1)
    m.add(le(a * 0.25 + b * 0.5 + fixed * 0.0, 0.5))
    m.minimise(a * -1.0 + b * -1.0)
    assert CPSAT.decline_reason(m) is None
    result = CPSAT.solve(m, time_limit=None, optimise=True)
    assert result.status is Status.OPTIMAL and result.objective == -1.0


@pytest.mark.parametrize(
    "build, words",
    [
        (lambda m, x: m.add(eq(x * 3, 1)), "0.333"),  # x = 1/3: no decimal grid holds it
        (lambda m, x: m.add(le(x, 1 / 7)), "0.142857"),
        (lambda m, x: m.minimise(x * (1 / 3)), "objective"),
        (lambda m, x: m.add(le(x + m.var("far", -1e15, 1e15), 0.5)), "2^53"),  # 1e15 in tenths overflows
    ],
)
def test_numbers_no_grid_holds_are_declined(build, words: str) -> None:
    m = Model(grid_exact=True)
    x = m.var("x", 0, 10)
    m.minimise(x + 0.0)
    build(m, x)
    reason = CPSAT.decline_reason(m)
    assert reason is not None and words in reason
    result = CPSAT.solve(m, time_limit=None, optimise=True)
    assert result.status is Status.ERROR and reason in result.message


def test_euclidean_length_cuts_are_declined(seed_world) -> None:
    enc = Encoding(parse_formula("F GoTo(dock)"), seed_world, 3, [])
    enc.model.minimise(enc.euclidean_lengths(8))
    assert not enc.model.grid_exact
    assert CPSAT.solve(enc.model, time_limit=None, optimise=True).status is Status.ERROR


# ---------------------------------------------------------------- export, status mapping, registry


def test_export_writes_a_model_cp_sat_reads_back(seed_model: Encoding, tmp_path: Path) -> None:
    model = seed_model.model
    for name in ("m.pbtxt", "M.PBTXT"):
        CPSAT.export(model, str(tmp_path / name))
        proto = text_format.Parse((tmp_path / name).read_text(), cp_model_pb2.CpModelProto())
        assert len(proto.variables) == len(model.variables) and proto.objective.coeffs
    CPSAT.export(model, str(tmp_path / "m.pb"))
    binary = cp_model_pb2.CpModelProto()
    binary.ParseFromString((tmp_path / "m.pb").read_bytes())
    assert binary == proto
    again = cp_model.CpModel()
    again.proto.parse_text_format((tmp_path / "m.pbtxt").read_text())
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    assert solver.solve(again) == cp_model.OPTIMAL and solver.objective_value == 42500.0  # grid of 1 mm: same units


@pytest.mark.parametrize("name", ["m.lp", "m.smt2", "m.pb.txt", "m.txt", "m"])
def test_export_needs_pb_or_pbtxt(tmp_path: Path, name: str) -> None:
    m = Model()
    m.minimise(m.binary("b") + 0.0)
    with pytest.raises(InputError, match=r"\.pbtxt .*\.pb"):
        CPSAT.export(m, str(tmp_path / name))
    assert not (tmp_path / name).exists()


def test_export_of_a_declined_model_says_why(tmp_path: Path) -> None:
    m = Model()
    m.minimise(m.var("x", 0, 1) + 0.0)
    with pytest.raises(InputError, match="does not claim that an integer grid"):
        CPSAT.export(m, str(tmp_path / "m.pb"))


def test_cp_sat_statuses_map_to_ours() -> None:
    m = Model()
    m.binary("b")
    lowering, any_plan = CPSAT.lower(m, optimise=True), CPSAT.lower(m, optimise=False)
    solver, _ = CPSAT.run(lowering, time_limit=None, watch=Watch())
    assert CPSAT.read_back(lowering, (solver, cp_model.MODEL_INVALID)).status is Status.ERROR
    unknown = CPSAT.read_back(lowering, (solver, cp_model.UNKNOWN))
    assert unknown.status is Status.UNKNOWN and unknown.message
    assert CPSAT.read_back(lowering, (solver, cp_model.FEASIBLE)).status is Status.FEASIBLE
    assert CPSAT.read_back(any_plan, (solver, cp_model.OPTIMAL)).status is Status.FEASIBLE  # none was asked for
    assert CPSAT.read_back(lowering, (solver, cp_model.OPTIMAL)).status is Status.OPTIMAL


def test_registry_knows_cpsat_without_importing_ortools_early() -> None:
    assert get_backend(" CpSat ").name == "cpsat"
    assert "cpsat" in dict(available_solvers())
    probe = (
        "import sys; from itmp_cli.backends import choose;"
        "from itmp_cli.model.core import Model; m = Model(); m.binary('b');"
        "assert choose(m)[0] == 'cpsat'; print('ortools' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=60).stdout
    assert out.strip() == "False"


def test_six_decimals_of_a_large_coordinate_set_the_grid(tmp_path) -> None:
    # Regression: a relative tolerance of 1e-9 took 1234.567891 for 1234.56789 and put the model on a
    # grid of 1/10^5, where CP-SAT's answer missed the drop-off point by 1e-6.
    from itmp_cli.backends.cpsat import Grid

    world = World.model_validate(
        {
            "workspace": {"x": [0, 2000], "y": [0, 2000]},
            "robot": {"start": [10, 10], "size": 1.2},
            "locations": {"p": [1234.567891, 500]},
        }
    )
    encoding = Encoding(parse_formula("F GoTo(p)"), world, 1, [])
    encoding.model.minimise(encoding.motion)
    assert Grid(encoding.model).scale == 10**6
    result = CpSatBackend().solve(encoding.model, time_limit=10, optimise=True)
    assert result.status is Status.OPTIMAL and result.objective == pytest.approx(1224.567891 + 490)


def test_auto_turns_to_highs_when_cpsat_fails(seed_world, monkeypatch) -> None:
    from itmp_cli.planning.planner import Planner
    from itmp_cli.planning.request import Request

    lines: list[str] = []
    monkeypatch.setattr(CpSatBackend, "solve", lambda self, model, **_: Result(Status.ERROR, message="a test failure"))
    planner = Planner(ast.Mission(parse_formula("F GoTo(dock)")), seed_world, Request(always_solve=True), lines.append)
    plan = planner.plan()
    assert plan.status == "optimal" and plan.solver == "highs" and plan.objective_value == pytest.approx(20500.0)
    assert any("cpsat failed (a test failure); trying highs" in line for line in lines)
