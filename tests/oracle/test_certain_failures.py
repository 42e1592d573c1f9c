"""A reason for every "no plan" known before solving (oracle/diagnose.py, certain_failures): said as the
reason of exit 1 by ``itmp plan``, with no solve, and as a warning by ``itmp check``."""

from __future__ import annotations

import pytest
from conftest import run_itmp

from itmp_cli.errors import NoPlanError, SpecError
from itmp_cli.oracle.diagnose import certain_failures
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import parse_formula
from itmp_cli.spec.ast import Mission
from itmp_cli.world import World

MAZE = {
    "workspace": {"x": [0, 100], "y": [0, 100]},
    "robot": {"start": [5, 5], "size": 2},
    "obstacles": [
        {"name": "w1", "x": [10, 12], "y": [0, 90]},
        {"name": "w2", "x": [22, 24], "y": [10, 100]},
        {"name": "w3", "x": [34, 36], "y": [0, 90]},
        {"name": "w4", "x": [46, 48], "y": [10, 100]},
    ],
    "regions": {
        "start_zone": {"x": [0, 8], "y": [0, 8]},
        "far": {"x": [90, 100], "y": [0, 100]},
        "in_wall": {"x": [10, 12], "y": [20, 30]},
        "past_w1": {"x": [14, 20], "y": [0, 100]},
    },
    "locations": {"goal": [80, 50], "dock1": [70, 20], "dock2": [70, 80], "corner": [2, 2]},
    "objects": [{"id": 1, "position": [5, 50], "approach": [90]}],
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
        ("F in(in_wall)", "in(in_wall) can never hold: no steps from the start reach it"),
        ("F GoTo(corner) & G !through(start_zone)", "GoTo(corner) lies inside start_zone, which 'G !through(start_zone)'"),
        ("F GoTo(goal) & G !in(far) & F in(far)", "in(far) lies inside far, which 'G !in(far)' keeps the robot out of"),
        ("y >= 0 U[0,1] in(past_w1)", "in(past_w1) needs at least 2 steps from the start"),
        ("PickUp[1] U[1,2] DropOff[1, goal]", "DropOff[1, goal] needs at least"),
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


# ---------------------------------------------------------------------------- never claimed wrongly

OPEN_ROOM = World.model_validate(
    {
        "workspace": {"x": [0, 10], "y": [0, 10]},
        "robot": {"start": [1, 1], "size": 1, "heading": 90},
        "regions": {"z": {"x": [0, 3], "y": [0, 3]}, "w": {"x": [5, 9], "y": [5, 9]}},
        "locations": {"p": [7, 7]},
    }
)
ATOMS = [
    "in(z)",
    "in(w)",
    "at(p)",
    "GoTo(p)",
    "GoHome",
    "home",
    "theta = 90",
    "theta = 45",
    "theta = 0",
    "x <= 2",
    "y >= 6",
    "through(w)",
]


def _formulas():
    from hypothesis import strategies as st

    atoms = st.sampled_from(ATOMS)
    bounds = st.sampled_from(["", "[0,2]", "[1,3]", "[0,0]"])

    def grow(inner):
        unary = st.tuples(st.sampled_from(["!", "G", "F", "X", "Y"]), bounds, inner).map(
            lambda t: f"{t[0]}{t[1] if t[0] in 'GF' else ''} ({t[2]})"
        )
        binary = st.tuples(inner, st.sampled_from(["&", "|", "->", "U", "S"]), bounds, inner).map(
            lambda t: f"({t[0]}) {t[1]}{t[2] if t[1] in 'US' else ''} ({t[3]})"
        )
        return unary | binary

    return st.recursive(atoms, grow, max_leaves=5)


def _traces(rng, count: int) -> list[dict]:
    """Random traces of GoTo and Stay steps over the corners, the start, p and region points."""
    spots = [(1.0, 1.0), (7.0, 7.0), (2.0, 2.0), (6.0, 6.0), (8.0, 1.0), (1.0, 8.0)]
    out = []
    for _ in range(count):
        points = [{"k": 0, "primitive": "Start", "x": 1.0, "y": 1.0, "theta": 90.0}]
        for k in range(1, rng.randint(1, 6) + 1):
            x, y = rng.choice(spots) if rng.random() < 0.8 else (points[-1]["x"], points[-1]["y"])
            primitive = "GoTo" if rng.random() < 0.8 else "Stay"
            if primitive == "Stay":
                x, y = points[-1]["x"], points[-1]["y"]
            theta = rng.choice([0.0, 90.0, 180.0, 270.0]) if primitive == "GoTo" else points[-1]["theta"]
            points.append({"k": k, "primitive": primitive, "x": x, "y": y, "theta": theta})
        for w in points:
            w |= {
                "carrying": None,
                "object": None,
                "objects": {},
                "target": [w["x"], w["y"]] if w["primitive"] == "GoTo" else None,
            }
        out.append({"horizon": len(points) - 1, "objective": {"kind": "feasible", "value": 0.0}, "waypoints": points})
    return out


def test_a_certain_failure_is_never_claimed_for_a_formula_some_trace_satisfies() -> None:
    """Random formulas against random traces: wherever the diagnosis says "cannot hold", no trace may
    satisfy the formula (the checker judges). Traces ignore nothing the formulas read: no obstacles."""
    import random

    from hypothesis import HealthCheck, given, settings

    from itmp_cli.check.verify import truth_values

    rng = random.Random(7)
    traces = _traces(rng, 60)
    claims = []

    @settings(max_examples=300, derandomize=True, deadline=None, suppress_health_check=list(HealthCheck))
    @given(_formulas())
    def check(text: str) -> None:
        try:
            formula = parse_formula(text)
        except SpecError:  # e.g. a task chain with a window from 0: refused, nothing to diagnose
            return
        found = certain_failures(Mission(formula), OPEN_ROOM)
        if found:
            claims.append(text)
            satisfied = [t for t in traces if truth_values(formula, OPEN_ROOM, t)[0]]
            assert not satisfied, (text, found, satisfied[0])

    check()
    assert len(claims) >= 20  # the property was exercised, not vacuous
