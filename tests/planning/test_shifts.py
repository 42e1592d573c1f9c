"""next and prev compose with the trace's stutter at both ends, in the encoder and the checker alike."""

from __future__ import annotations

import pytest

from itmp_cli.check.verify import verify_plan
from itmp_cli.errors import NoPlanError
from itmp_cli.planning.planner import Planner
from itmp_cli.planning.request import Request
from itmp_cli.spec import ast, format_formula, parse_formula


def test_prev_of_next_stutters_at_the_start(seed_world) -> None:
    # prev(next(x)) at 0 reads x at 1 (prev stutters at 0, then next): not x itself. Regression: the
    # two shifts once cancelled in the syntax tree, and a plan moving at its first step passed.
    moved = parse_formula("X GoTo(-3000, -2000) & prev(next(x)) = x")
    assert format_formula(moved) == "X GoTo(-3000, -2000) & prev(next(x)) = x"
    with pytest.raises(NoPlanError):
        Planner(ast.Mission(moved), seed_world, Request(max_horizon=3)).plan()
    tautology = parse_formula("X GoTo(-3000, -2000) & prev(next(x)) = next(x)")
    plan = Planner(ast.Mission(tautology), seed_world, Request()).plan()
    assert plan.verified and plan.horizon == 1
    assert verify_plan(moved, seed_world, plan.to_json(timing=False))  # the checker rejects it for the other


def test_shifts_of_one_direction_still_add_up() -> None:
    mixed = parse_formula("F next(next(x)) - prev(prev(prev(x))) >= 0")
    assert format_formula(mixed) == "F -prev(prev(prev(x))) + next(next(x)) >= 0"
    assert parse_formula(format_formula(mixed)) == mixed
    ((term, _),) = parse_formula("F next(next(x)) >= 0").arg.lhs.coefs
    assert term.shifts == (2,)
    ((term, _),) = parse_formula("F next(prev(next(x))) >= 0").arg.lhs.coefs
    assert term.shifts == (1, -1, 1)
