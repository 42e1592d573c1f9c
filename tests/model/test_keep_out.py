"""Keep-out regions and the robot's body (issue 13): ``G !through(r)``, ``keep_out: true``, walls and
margins. Each is planned by the solvers and judged by the independent checker, which tests segments
exactly, not by the side rule the encoder uses."""

from __future__ import annotations

import pytest
from conftest import run_itmp

from itmp_cli.check.verify import verify_plan
from itmp_cli.errors import NoPlanError, SpecError, WorldError
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import parse_formula
from itmp_cli.spec.ast import Mission
from itmp_cli.world import World

OPEN = {
    "workspace": {"x": [0, 10000], "y": [0, 10000]},
    "robot": {"start": [1000, 5000], "size": 200},
    "regions": {"z": {"x": [4000, 6000], "y": [3000, 7000]}},
    "locations": {"b": [9000, 5000]},
}


def world(**changes) -> World:
    data = {**OPEN, **changes}
    return World.model_validate(data)


def plan(text: str, w: World, **options):
    return Planner(Mission(parse_formula(text)), w, Request(**options)).plan()


def crosses(result, lo: tuple[float, float], hi: tuple[float, float]) -> bool:
    """Whether some step of the plan passes through the open box (sampled finely: an independent test)."""
    points = [(p["x"], p["y"]) for p in result.to_json(timing=False)["waypoints"]]
    for (ax, ay), (bx, by) in zip(points, points[1:]):
        for i in range(1001):
            t = i / 1000
            x, y = ax + t * (bx - ax), ay + t * (by - ay)
            if lo[0] < x < hi[0] and lo[1] < y < hi[1]:
                return True
    return False


def test_g_not_in_lets_a_step_cross_the_region() -> None:
    """The surprise of the issue: instants outside z, the segment straight through it."""
    result = plan("F GoTo(b) & G !in(z)", world(), solver="cpsat")
    assert result.objective_value == pytest.approx(8000)
    assert crosses(result, (4000, 3000), (6000, 7000))


@pytest.mark.parametrize("solver", ["cpsat", "highs", "z3"])
def test_g_not_through_keeps_the_path_out(solver: str) -> None:
    """Round z: down or up 2000 and back, 8000 + 4000."""
    result = plan("F GoTo(b) & G !through(z)", world(), solver=solver)
    assert result.objective_value == pytest.approx(12000)
    assert not crosses(result, (4000, 3000), (6000, 7000))


def test_through_is_false_at_instant_0_and_checked_exactly() -> None:
    """A plan that crosses z fails the checker's `G !through(z)`; the same steps pass `G !in(z)`."""
    crossing = plan("F GoTo(b) & G !in(z)", world(), solver="cpsat").to_json(timing=False)
    assert verify_plan(parse_formula("F GoTo(b) & G !in(z)"), world(), crossing) == []
    assert [v.kind for v in verify_plan(parse_formula("F GoTo(b) & G !through(z)"), world(), crossing)] == ["spec"]


@pytest.mark.parametrize("text", ["F through(z)", "!G !through(z)", "G (through(z) <-> in(z))", "F GoHome -> through(z)"])
def test_through_required_true_is_refused_with_a_hint(text: str) -> None:
    with pytest.raises(SpecError, match=r"can only be required false, as in 'G !through\(z\)'"):
        parse_formula(text)


def test_through_on_the_left_of_an_implication_is_required_false() -> None:
    parse_formula("G (through(z) -> F GoHome)")


def test_a_keep_out_region_is_an_obstacle_for_the_footprint_and_still_a_region() -> None:
    w = world(regions={"z": {"x": [4000, 6000], "y": [3000, 7000], "keep_out": True}, "c": OPEN["regions"]["z"]})
    result = plan("F GoTo(b)", w, solver="cpsat")
    # Round z inflated by the clearance 100: 8000 + 2 * 2100.
    assert result.objective_value == pytest.approx(12200)
    assert not crosses(result, (3900, 2900), (6100, 7100))
    with pytest.raises(NoPlanError):
        plan("F in(z)", w, solver="cpsat")  # the region is named; its interior cannot be reached


def test_walls_keep_the_whole_footprint_inside() -> None:
    """A 700 gap between a pillar and the top wall: a 600 robot passes; with a 100 margin it does not."""
    data = {
        "workspace": {"x": [0, 5000], "y": [0, 3000], "walls": True},
        "robot": {"start": [500, 500], "size": 600},
        "obstacles": [{"name": "pillar", "x": [2000, 2600], "y": [0, 2300]}],
        "locations": {"goal": [4500, 500]},
    }
    result = plan("F GoTo(goal)", World.model_validate(data), solver="cpsat", always_solve=True)
    assert result.objective_value == pytest.approx(8200)  # up to y = 2600: the pillar's top plus 300
    assert all(300 - 1e-6 <= w.y <= 2700 + 1e-6 and 300 - 1e-6 <= w.x <= 4700 + 1e-6 for w in result.waypoints)
    with pytest.raises(NoPlanError, match="walled off"):
        plan("F GoTo(goal)", World.model_validate(data).with_margin(100), solver="cpsat")
    without_walls = {**data, "workspace": {"x": [0, 5000], "y": [0, 3000]}}
    assert plan("F GoTo(goal)", World.model_validate(without_walls), solver="cpsat").objective_value == pytest.approx(8200)


def test_a_margin_that_puts_the_start_in_an_obstacle_is_an_input_error() -> None:
    data = {**OPEN, "workspace": {"x": [0, 10000], "y": [0, 10000], "walls": True}}
    with pytest.raises(WorldError, match="with --margin 1000: .* lies inside the workspace's left wall"):
        World.model_validate(data).with_margin(1000)


def test_check_suggests_through_for_g_not_in(tmp_path) -> None:
    (tmp_path / "m.ltl").write_text("F GoTo(b) & G !in(z)\n")
    (tmp_path / "w.yaml").write_text(__import__("yaml").safe_dump(OPEN))
    done = run_itmp("check", tmp_path / "m.ltl", tmp_path / "w.yaml")
    assert done.returncode == 0
    assert "write 'G !through(z)'" in done.stderr


def test_the_body_example_of_the_readme() -> None:
    """specs/body: walls, a margin, a blocking box and a keep-out region together (README)."""
    from conftest import ROOT

    from itmp_cli.spec import load_formula
    from itmp_cli.world import load_world

    world = load_world(ROOT / "specs" / "body" / "world.yaml")
    result = Planner(load_formula(ROOT / "specs" / "body" / "mission.ltl"), world, Request()).plan()
    assert result.objective_value == pytest.approx(18900)
    assert result.verified
