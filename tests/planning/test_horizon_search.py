"""The automatic horizon search does not stop inside a plateau the bounded operators explain, never
searches past the formula's reach, and claims "global" when it has covered it (planning/search.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from itmp_cli.errors import NoPlanError
from itmp_cli.oracle.bounds import reach_bound
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import parse_formula
from itmp_cli.spec.ast import Mission
from itmp_cli.world import World, load_world

ROOT = Path(__file__).resolve().parents[2]
PLATEAU = ROOT / "specs" / "plateau"

ROOM = World.model_validate(
    {
        "workspace": {"x": [0, 10000], "y": [0, 10000]},
        "robot": {"start": [1000, 1000], "size": 200},
        "obstacles": [{"name": "wall", "x": [4000, 6000], "y": [0, 7000]}],
        "regions": {
            "a": {"x": [2000, 3000], "y": [8000, 9000]},
            "b": {"x": [8000, 9000], "y": [8000, 9000]},
            "c": {"x": [8000, 9000], "y": [1000, 2000]},
        },
        "locations": {"goal": [9000, 1000]},
    }
)


def plan(text: str, world: World = ROOM, **options):
    planner = Planner(Mission(parse_formula(text)), world, Request(**options))
    return planner.plan(), planner


def test_a_dwell_behind_a_plateau_is_found() -> None:
    """Horizons 3 to 5 give 19000 (end in c, or in a by the end's clipping); 6 dwells in a, then b: 14000."""
    result, _ = plan((PLATEAU / "mission.ltl").read_text(), load_world(PLATEAU / "world.yaml"))
    assert result.objective_value == pytest.approx(14000)
    assert result.horizon == 6
    assert result.optimality == "global"  # F in(b) costs at least 14000 from the start
    # The dwell's steps go nowhere: shown as the Stays they are (planning/tidy.py).
    assert [w.primitive for w in result.waypoints] == ["Start", "GoTo", "Stay", "Stay", "Stay", "Stay", "GoTo"]


def test_the_plateau_is_crossed_without_a_bound_too() -> None:
    """Fewest GoTo steps first (no geometric bound applies): horizons 3 to 5 need three GoTo steps, and
    only horizon 6 has the two of a dwell in a, then b; patience alone must get there."""
    result, _ = plan("F (G[0,4] in(a) | G[0,4] in(c)) & F in(b)", objective="waypoints,manhattan")
    assert result.values == {"waypoints": 2, "manhattan": pytest.approx(14000)}
    assert result.horizon == 6


@pytest.mark.parametrize("solver", ["cpsat", "highs"])
def test_a_bounded_mission_is_searched_to_its_reach_and_proven_global(solver: str) -> None:
    """``F[0,4]`` looks no further than instant 4: horizon 4's answer covers every larger horizon."""
    result, planner = plan("F[0,4] in(b) & G !in(c)", solver=solver, always_solve=True)
    assert result.objective_value == pytest.approx(14000)
    assert result.optimality == "global"
    assert planner.search_ran_out is False


def test_no_plan_within_the_reach_says_no_horizon_helps() -> None:
    """Reaching b needs two steps round the wall; F[0,1] allows one, and no larger horizon can help.
    (The diagnosis does not see through the conjunction, so the search itself must stop at instant 1.)"""
    with pytest.raises(NoPlanError, match="looks no further than instant 1"):
        plan("F[0,1] (in(b) & x >= 8500)", solver="cpsat")


@pytest.mark.parametrize(
    "text",
    [
        "F in(b)",
        "F (in(a) & F in(b))",
        "F (G[0,4] in(a) | G[0,4] in(c)) & F in(b)",
        "F x >= 9000 & F y >= 9000",
        "F (in(c) & F GoTo(goal)) | F in(a)",
        "(y >= 500) U in(b)",
        "GoTo(goal) U in(b)",
        "F (y >= 8500 & X F GoHome)",
    ],
)
def test_the_reach_bound_is_below_the_optimum_found_without_it(text: str) -> None:
    """The slides formulation uses no geometry (no bound, no cut): its optimum must not be below the bound."""
    formula = parse_formula(text)
    result, _ = plan(text, formulation="slides", solver="cpsat", max_horizon=8)
    assert reach_bound(formula, ROOM) <= result.objective_value + 1e-6


@pytest.mark.parametrize(
    "text",
    [
        "F[0,3] in(b) & G[0,3] !in(c)",
        "G[0,2] y >= 500 & F[1,4] (in(a) | in(c))",
        "F[0,4] (in(c) & X in(c))",
        "(y >= 900) U[0,4] in(b)",
    ],
)
def test_no_horizon_past_the_reach_does_better(text: str) -> None:
    """The cap's argument (spec/reach.py): a plan of a larger horizon, cut at the reach, is a plan too.
    Checked against fixed horizons past it, solved without the geometry (the slides formulation)."""
    from itmp_cli.spec.reach import temporal_reach

    reach = temporal_reach(parse_formula(text))
    assert reach is not None
    searched, _ = plan(text, solver="cpsat")
    assert searched.horizon <= reach and searched.optimality == "global"
    for horizon in (reach + 1, reach + 2):
        fixed, _ = plan(text, solver="cpsat", horizon=horizon, formulation="slides")
        assert fixed.objective_value >= searched.objective_value - 1e-6
