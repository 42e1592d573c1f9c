"""The planner end to end: the seed plan, objectives, solvers, operators, and exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import OPERATOR_CASES, ROOT, SEED_SPEC, SEED_WORLD, run_itmp, run_itmp_process

from itmp_cli.backends import Status
from itmp_cli.backends.milp import _status
from itmp_cli.errors import NoPlanError
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import ast, parse_formula

GOLDEN = ROOT / "tests" / "golden"


def plan_for(text: str, world, **request) -> dict:
    mission = ast.Mission(parse_formula(text), "test.ltl")
    return Planner(mission, world, Request(**request)).plan().to_json(timing=False)


@pytest.mark.parametrize(
    "solver, always_solve, reported",
    [
        ("cbc", True, {"chosen_by": "user", "name": "cbc", "used": True}),
        ("highs", True, {"chosen_by": "user", "name": "highs", "used": True}),
        ("cbc", False, {"chosen_by": "user", "name": "cbc", "used": False}),
        ("auto", False, {"chosen_by": "auto", "name": "none", "used": False}),
        ("auto", True, {"chosen_by": "auto", "name": "cpsat", "used": True}),
    ],
)
def test_seed_plan_is_optimal_with_increasing_task_instants(seed_world, solver: str, always_solve: bool, reported: dict) -> None:
    plan = plan_for(SEED_SPEC.read_text(), seed_world, solver=solver, always_solve=always_solve)
    assert plan["status"] == "optimal"
    # the exact-geometry first plan meets the bound: the solver runs only when asked to
    assert plan["solver"] == reported
    assert plan["objective"] == {"kind": "manhattan", "value": 42500.0, "values": {"manhattan": 42500.0}, "bound": 42500.0}
    assert plan["optimality"] == "global"  # the exact chain of shortest legs: no horizon does better
    assert plan["horizon"] == 8 and plan["verified"] is True
    instants = [t["k"] for t in plan["tasks"]]
    assert [t["task"] for t in plan["tasks"]] == ["PickUp[1]", "DropOff[1, (-4000, 4000)]", "GoHome"]
    assert instants == sorted(instants) and len(set(instants)) == 3


@pytest.mark.parametrize("mission, expected, horizon", OPERATOR_CASES)
def test_operators_give_the_hand_computed_optimum(seed_world, mission: str, expected: float, horizon: int) -> None:
    plan = plan_for(mission, seed_world)
    assert plan["status"] == "optimal" and plan["verified"] is True
    assert plan["objective"]["value"] == pytest.approx(expected, abs=1e-6)
    assert plan["horizon"] == horizon


def test_feasible_and_waypoint_objectives(seed_world) -> None:
    spec = SEED_SPEC.read_text()
    feasible = plan_for(spec, seed_world, objective="feasible")
    assert feasible["status"] == "feasible" and feasible["optimality"] is None
    assert feasible["objective"] == {"kind": "feasible", "value": 0.0, "values": {"feasible": 0.0}, "bound": None}
    fewest = plan_for(spec, seed_world, objective="waypoints")  # fewest GoTo steps, then the shortest
    assert fewest["objective"] == {
        "kind": "waypoints,manhattan",
        "value": 6.0,
        "values": {"waypoints": 6.0, "manhattan": 42500.0},
        "bound": None,
    }
    assert sum(w["primitive"] == "GoTo" for w in fewest["waypoints"]) == 6
    moves = fewest["waypoints"]
    length = sum(abs(b["x"] - a["x"]) + abs(b["y"] - a["y"]) for a, b in zip(moves, moves[1:]))
    assert length == pytest.approx(42500.0)  # then the shortest such plan


def test_geometry_settles_only_a_manhattan_objective_at_a_horizon_the_first_plan_fits(seed_world) -> None:
    spec = SEED_SPEC.read_text()
    padded = plan_for(spec, seed_world, horizon=10)
    assert padded["solver"]["used"] is False and padded["optimality"] == "global" and padded["horizon"] == 10
    assert [w["primitive"] for w in padded["waypoints"][-2:]] == ["Stay", "Stay"]
    # A one-step mission the geometry settles for Manhattan alone, so the other cases stay cheap to solve.
    short = "F GoTo(-3000, -2000)"
    assert plan_for(short, seed_world)["solver"]["used"] is False
    assert plan_for(short, seed_world, objective="manhattan,waypoints")["solver"]["used"] is True
    assert plan_for(short, seed_world, objective="euclidean")["solver"]["used"] is True
    assert plan_for(short, seed_world, formulation="slides")["solver"]["used"] is True  # no geometry


def test_fixed_horizon_too_short_has_no_plan(seed_world) -> None:
    with pytest.raises(NoPlanError, match="within horizon 7"):
        plan_for(SEED_SPEC.read_text(), seed_world, horizon=7)


def test_infeasible_mission_says_why(seed_world) -> None:
    with pytest.raises(NoPlanError) as info:
        plan_for("F GoTo(0, 2000)", seed_world, max_horizon=3)
    assert "GoTo(0, 2000) can never complete: the point (0, 2000) is inside obstacle 'wall'" in str(info.value)


class _FakeProblem:
    def __init__(self, status: int, sol_status: int):
        self.status, self.sol_status = status, sol_status


@pytest.mark.parametrize(
    "status, sol_status, expected",
    [
        (1, 1, Status.OPTIMAL),
        (1, 2, Status.FEASIBLE),  # PuLP 3 says Optimal after a time limit with an incumbent
        (-1, -1, Status.INFEASIBLE),
        (0, 0, Status.UNKNOWN),
        (-2, -2, Status.ERROR),
    ],
)
def test_pulp_status_is_read_with_sol_status(status: int, sol_status: int, expected: Status) -> None:
    assert _status(_FakeProblem(status, sol_status)) is expected


# ---------------------------------------------------------------- the command line


@pytest.fixture(scope="module")
def seed_json() -> str:
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, "--format", "json", "--no-timing")
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_golden_json(seed_json: str) -> None:
    assert seed_json == (GOLDEN / "seed.json").read_text()
    data = json.loads(seed_json)
    assert sorted(data) == ["horizon", "objective", "optimality", "solver", "status", "tasks", "verified", "waypoints"]
    assert sorted(data["waypoints"][0]) == ["carrying", "k", "object", "objects", "primitive", "target", "theta", "x", "y"]


def test_golden_table_and_determinism() -> None:
    first = run_itmp_process("plan", SEED_SPEC, SEED_WORLD, "--no-timing")  # as a shell script sees it
    second = run_itmp("plan", SEED_SPEC, SEED_WORLD, "--no-timing")
    assert first.returncode == 0, first.stderr
    assert first.stdout == second.stdout == (GOLDEN / "seed.table.txt").read_text()
    assert "objective  manhattan = 42500" in first.stdout and "status     optimal" in first.stdout


def test_timing_only_when_asked() -> None:
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, "--format", "json", "--solver", "highs", "--always-solve")
    assert done.returncode == 0, done.stderr
    data = json.loads(done.stdout)  # HiGHS's banner is kept off stdout
    assert data["solver"]["name"] == "highs" and data["solver"]["solve_ms"] > 0 and "build_ms" in data["solver"]
    assert data["objective"]["value"] == 42500.0


def test_outputs_written_to_files(tmp_path: Path, seed_json: str) -> None:
    out, lp, mps = tmp_path / "plan.json", tmp_path / "model.lp", tmp_path / "model.mps"
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, "-f", "json", "--no-timing", "-o", out, "--export-model", lp)
    assert done.returncode == 0, done.stderr
    assert done.stdout == "" and out.read_text() == seed_json
    assert "Minimize" in lp.read_text() or "MINIMIZE" in lp.read_text()
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, "-f", "csv", "--export-model", mps, "--horizon", "8")
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[0] == "k,primitive,object,target_x,target_y,x,y,theta,carrying,obj_1_x,obj_1_y"
    assert len(done.stdout.splitlines()) == 10 and "ROWS" in mps.read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.lp", "model.mps", "plan.json"]  # no temporaries left


def test_verify_command_accepts_a_printed_plan(tmp_path: Path, seed_json: str) -> None:
    path = tmp_path / "plan.json"
    path.write_text(seed_json)
    done = run_itmp("verify", SEED_SPEC, SEED_WORLD, path)
    assert done.returncode == 0 and "valid" in done.stdout


def test_verify_command_rejects_the_slides_plan() -> None:
    done = run_itmp("verify", SEED_SPEC, SEED_WORLD, ROOT / "tests" / "data" / "slides_cplex_plan.json")
    assert done.returncode == 4
    assert "5 -> 6" in done.stderr and "wall" in done.stderr


def test_check_prints_the_normalised_formula(tmp_path: Path) -> None:
    spec = tmp_path / "m.ltl"
    spec.write_text("# comment\n□(x<=4000) ∧ ◇ GoTo(dock)\n")
    done = run_itmp("check", spec, SEED_WORLD)
    assert done.returncode == 0 and done.stdout == "G x <= 4000 & F GoTo(dock)\n"


@pytest.mark.parametrize(
    "spec_text, args, code, fragment",
    [
        ("PickUp[1] U\n DropOff[1, (-4000 4000)]", (), 2, "m.ltl:2:20: unexpected '4000'; expected ','"),
        ("", (), 2, "the spec is empty"),
        ("F GoTo(nowhere)", (), 2, "unknown location 'nowhere'"),
        ("F in(attic)", (), 2, "unknown region 'attic'"),
        ("F PickUp[7]", (), 2, "object 7 is not in the world"),
        ("F GoTo(0, 2000)", ("--max-horizon", "3"), 1, "inside obstacle 'wall'"),
        ("F GoHome", ("--solver", "gurobi-9000"), 2, "Invalid value for '--solver'"),
        ("F GoHome", ("--objective", "fastest"), 2, "unknown objective 'fastest'"),
        ("F GoHome", ("--objective", "euclidean,manhattan"), 2, "'euclidean' can only be the last"),
        ("F GoHome", ("--horizon", "0"), 2, "--horizon"),
        ("F GoHome", ("--export-model", "model.txt"), 2, "needs a file name ending in .lp, .mps, .smt2, .pb, .pbtxt, got"),
        ("F GoHome", ("--solver", "cbc", "--export-model", "model.smt2"), 2, "with cbc needs a .lp or .mps file"),
    ],
)
def test_exit_codes_and_messages(tmp_path: Path, spec_text: str, args: tuple[str, ...], code: int, fragment: str) -> None:
    spec = tmp_path / "m.ltl"
    spec.write_text(spec_text)
    done = run_itmp("plan", spec, SEED_WORLD, *args, cwd=tmp_path)
    assert done.returncode == code, done.stderr
    assert fragment in done.stderr
    assert done.stdout == "" and "Traceback" not in done.stderr


def test_bad_world_and_bytes_exit_2(tmp_path: Path) -> None:
    world = tmp_path / "w.yaml"
    world.write_text(SEED_WORLD.read_text().replace("size: 600", "size: 0"))
    done = run_itmp("plan", SEED_SPEC, world)
    assert done.returncode == 2 and "robot.size" in done.stderr and "w.yaml:6:" in done.stderr
    spec = tmp_path / "m.ltl"
    spec.write_bytes(b"F \xffGoHome")
    done = run_itmp("check", spec)
    assert done.returncode == 2 and "not UTF-8" in done.stderr and "Traceback" not in done.stderr


def test_bare_task_warns_on_stderr(tmp_path: Path) -> None:
    spec = tmp_path / "m.ltl"
    spec.write_text("GoHome\n")
    done = run_itmp("check", spec)
    assert done.returncode == 0 and done.stdout == "GoHome\n"
    assert "did you mean 'F GoHome'" in done.stderr
    quiet = run_itmp("check", spec, "--quiet")
    assert quiet.stderr == ""


def test_version() -> None:
    done = run_itmp("--version")
    assert done.returncode == 0 and done.stdout.startswith("itmp ")


@pytest.mark.parametrize("mission", ["F (3000 * y >= 1000)", "F (x - 2500 * next(y) < -12000)"])
def test_large_coefficients_survive_rounding(seed_world, mission: str) -> None:
    # Regression: the printed plan's rounding, times a large coefficient, once broke the check (exit 4).
    plan = plan_for(mission, seed_world, max_horizon=4)
    assert plan["verified"] is True


def test_odd_approach_headings_survive_rounding() -> None:
    from itmp_cli.world import World

    world = World.model_validate(
        {
            "workspace": {"x": [0, 20000], "y": [0, 20000]},
            "robot": {"start": [1000, 1000], "size": 4000},
            "objects": [{"id": 1, "position": [10000, 10000], "approach": [10.0004]}],
        }
    )
    assert world.object(1).approach == (10.0,)
    plan = plan_for("F PickUp[1]", world)
    assert plan["verified"] is True and plan["waypoints"][-1]["theta"] == 10.0


@pytest.mark.parametrize(
    "mission, reason",
    [
        ("PickUp[1] U DropOff[1, (0, 2000)]", "no pose in front of (0, 2000) is reachable"),
        ("F GoTo(3000, 3300)", "inside obstacle 'wall'"),
    ],
)
def test_unreachable_chains_fail_fast_with_a_reason(seed_world, mission: str, reason: str) -> None:
    # Regression: these once searched every horizon (minutes) before saying there was no plan.
    with pytest.raises(NoPlanError) as info:
        Planner(ast.Mission(parse_formula(mission)), seed_world, Request()).prepare()
    headline = "cannot be reached in this order" if " U " in mission else "the task GoTo(3000, 3300) cannot be reached ("
    assert headline in str(info.value) and reason in str(info.value)


def test_byte_order_mark_is_ignored(tmp_path: Path) -> None:
    spec = tmp_path / "m.ltl"
    spec.write_bytes(b"\xef\xbb\xbfF GoHome\n")
    done = run_itmp("check", spec)
    assert done.returncode == 0 and done.stdout == "F GoHome\n"


def test_a_plan_the_time_limit_left_unproven_gets_a_warning_on_stderr(tmp_path: Path) -> None:
    # pickdrop-2 with a second PickUp[2] atom, so that object 2 may be picked up twice and the chain bound
    # skips its pick-up: CBC holds the first plan at once but cannot prove it within a few seconds
    written = run_itmp("bench", "--family", "pickdrop", "--sizes", "2", "--write-scenarios", str(tmp_path))
    chain, world = written.stdout.split()
    spec = tmp_path / "twice.ltl"
    spec.write_text(f"({Path(chain).read_text().splitlines()[-1]}) & G (PickUp[2] -> x >= 0)\n")
    done = run_itmp("plan", spec, world, "--solver", "cbc", "--time-limit", "2", "--format", "json")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["status"] == "feasible"
    assert "warning: the time limit stopped cbc before it proved this plan optimal" in done.stderr
    quiet = run_itmp("plan", spec, world, "--solver", "cbc", "--time-limit", "2", "--format", "json", "--quiet")
    assert quiet.returncode == 0 and quiet.stderr == ""


def test_an_exported_model_of_a_settled_plan_is_complete(tmp_path: Path) -> None:
    # no solver ran, but the file holds every obstacle and the bound: a solver finds the printed length
    import pulp

    mps = tmp_path / "model.mps"
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, "-f", "json", "--export-model", mps)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["solver"]["used"] is False
    _, problem = pulp.LpProblem.fromMPS(str(mps))
    problem.solve(pulp.HiGHS(msg=False))
    assert pulp.value(problem.objective) == pytest.approx(42500.0)


def test_a_search_the_time_limit_cut_short_says_so(seed_world) -> None:
    # no task chain, so no bound: after the plan at horizon 1 the search asks horizon 2 for a better one,
    # and here the "solver" runs out of time there
    from itmp_cli.backends import Result, Status

    planner = Planner(ast.Mission(parse_formula("F (x >= -3000 & y >= -1000)")), seed_world, Request(solver="cbc", time_limit=30))
    real, calls = planner.backend.solve, []

    def limited(model, **options):
        calls.append(model)
        return real(model, **options) if len(calls) == 1 else Result(Status.UNKNOWN)

    planner.backend.solve = limited
    plan = planner.plan()
    assert plan.status == "optimal" and plan.optimality == "horizon" and plan.horizon == 1
    assert planner.search_cut_short == 2


def test_verify_names_whole_plan_problems_as_such(tmp_path: Path, seed_json: str) -> None:
    edited = json.loads(seed_json)
    edited["objective"]["value"] = 40000.0
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps(edited))
    done = run_itmp("verify", SEED_SPEC, SEED_WORLD, plan)
    assert done.returncode == 4
    assert "plan: objective.value must be the value of the first criterion, 42500 in objective.values" in done.stderr
    assert "k=-1" not in done.stderr


def test_unknown_format_and_missing_file_messages(tmp_path: Path) -> None:
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, "--format", "xml")
    assert done.returncode == 2 and done.stdout == ""
    assert "'xml' is not one of table, json, csv" in done.stderr and "Value error" not in done.stderr
    missing = tmp_path / "nope.ltl"
    done = run_itmp("plan", missing, SEED_WORLD)
    assert done.returncode == 2 and done.stdout == ""
    assert f"error: {missing}: cannot read the spec: No such file or directory" in done.stderr  # no made-up line:column


def test_a_search_that_reaches_max_horizon_while_improving_says_so(tmp_path: Path) -> None:
    # No task chain, so the search starts at K = 1: no plan there (the wall), a plan at K = 2, and
    # --max-horizon 2 stops the search before K = 3 could be asked for a better one.
    spec = tmp_path / "m.ltl"
    spec.write_text("F (x >= 3000 & y >= 3000)\n")
    done = run_itmp("plan", spec, SEED_WORLD, "--formulation", "eager", "--max-horizon", "2", "-f", "json")
    assert done.returncode == 0, done.stderr
    assert "warning: the search stopped at --max-horizon 2 before it could rule out a better plan" in done.stderr


def test_an_output_that_cannot_be_written_fails_before_planning(tmp_path: Path) -> None:
    for option in ("-o", "--export-model"):
        done = run_itmp("plan", SEED_SPEC, SEED_WORLD, option, tmp_path / "missing" / "out.lp")
        assert done.returncode == 2 and "does not exist" in done.stderr and "Waypoints" not in done.stdout


@pytest.mark.parametrize("value, message", [("nan", "not a finite number"), ("inf", "not a finite number"), ("0", "too short")])
def test_time_limits_that_are_no_time(value: str, message: str) -> None:
    # Regression (issue 14, item 8): nan was refused as "should be >= 0.01".
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, "--time-limit", value)
    assert done.returncode == 2 and message in done.stderr


def test_a_huge_number_is_quoted_in_exponent_form(tmp_path: Path) -> None:
    # Regression (issue 14, item 8): an error about GoTo(1e308, 1e308) printed two 309-digit numbers.
    spec = tmp_path / "m.ltl"
    spec.write_text("F GoTo(1e308, 1e308)\n")
    done = run_itmp("plan", spec, SEED_WORLD)
    assert done.returncode == 1 and "(1e+308, 1e+308)" in done.stderr and "0" * 30 not in done.stderr


def test_long_flat_formulas_are_planned_and_the_nesting_limit_is_stated(tmp_path: Path) -> None:
    # Regression (issue 14, item 7): a conjunction of 500 terms or a chain of 500 tasks was refused
    # as "nested too deeply", a limit no message stated.
    flat, chain, deep = tmp_path / "flat.ltl", tmp_path / "chain.ltl", tmp_path / "deep.ltl"
    flat.write_text("F GoTo(-3000, -2000) & " + " & ".join(f"G x >= {-4000 - i}" for i in range(499)) + "\n")
    chain.write_text(" U ".join("GoTo(-3000, -2000)" if i % 2 else "GoHome" for i in range(500)) + "\n")
    deep.write_text(" & ".join("G x >= -4000" for _ in range(1200)) + "\n")
    planned = run_itmp("plan", flat, SEED_WORLD, "-f", "json")
    assert planned.returncode == 0, planned.stderr
    assert json.loads(planned.stdout)["objective"]["value"] == 1000.0
    checked = run_itmp("check", chain, SEED_WORLD)
    assert checked.returncode == 0 and checked.stdout.count(" U ") == 499
    refused = run_itmp("check", deep)
    assert refused.returncode == 2 and "levels deep; at most 1000 are allowed" in refused.stderr
    assert len(refused.stderr) < 400  # the message, not the whole line of formula


def test_the_time_limit_stops_a_long_geometry_pre_pass(tmp_path: Path) -> None:
    # Regression (issue 14, item 4): with 360 approach headings the exact geometry alone took about
    # 20 s, and --time-limit 5 covered only the solver calls after it. Its legs now take about 1 s, so the
    # limit is well below that: the geometry is surely running when it comes.
    world = tmp_path / "w.yaml"
    world.write_text(SEED_WORLD.read_text().replace("approach: [0]", "approach: [" + ", ".join(map(str, range(360))) + "]"))
    assert "approach: [0, 1, 2" in world.read_text()
    done = run_itmp("plan", SEED_SPEC, world, "--time-limit", "0.2")
    assert done.returncode == 3 and "the time limit ran out in the exact geometry" in done.stderr  # not after it
