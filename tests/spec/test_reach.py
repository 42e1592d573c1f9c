"""The formula's temporal reach and patience (spec/reach.py), which bound and steer the horizon search."""

from __future__ import annotations

import pytest

from itmp_cli.spec import parse_formula
from itmp_cli.spec.reach import patience, temporal_reach


@pytest.mark.parametrize(
    ("text", "reach", "wait"),
    [
        ("F[0,5] GoTo(goal)", 5, 5),
        ("X X F[1,2] in(a)", 4, 4),
        ("G[0,3] (x <= 3 & next(next(x)) <= 2)", 5, 5),
        ("in(a) U[0,4] in(b)", 4, 4),
        ("G[2,3] F[0,1] in(a) & F[0,6] GoHome", 6, 10),
        ("F (G[0,4] in(a) | G[0,4] in(c)) & F in(b)", None, 4),  # a side of | is enough: 4, not 8
        ("PickUp[1] U[1,3] DropOff[1]", None, 3),  # the task chain starts at any instant
        ("G in(a)", None, 0),
        ("F[0,2] Last in(a)", None, 2),
        ("x <= prev(x) & y <= 3", 0, 0),
    ],
)
def test_reach_and_patience(text: str, reach: int | None, wait: int) -> None:
    f = parse_formula(text)
    assert temporal_reach(f) == reach
    assert patience(f) == wait
