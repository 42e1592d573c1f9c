"""The encoder's claim that an integer grid holds an optimum (Model.grid_exact, docs/encoding.md)."""

from __future__ import annotations

import pytest

from itmp_cli.backends import choose
from itmp_cli.model.encoder import Encoding
from itmp_cli.spec import parse_formula


@pytest.mark.parametrize(
    "mission, exact",
    [
        ("PickUp[1] U DropOff[1, (-4000, 4000)] U GoHome", True),
        ("F GoTo(dock) & G (next(x) - x <= 500)", True),  # a difference of two coordinates
        ("F GoTo(dock) & G x >= -4500 & F theta = 90", True),  # one coordinate; theta is a sum of binaries
        ("F GoTo(dock) & G (x + y <= 3000)", False),  # two coordinates, not a difference
        ("F GoTo(dock) & G (2 * x - y >= -20000)", False),
    ],
)
def test_relations_decide_the_claim(seed_world, mission: str, exact: bool) -> None:
    encoding = Encoding(parse_formula(mission), seed_world, 4, [1])
    assert encoding.model.grid_exact is exact
    # off the grid, every coefficient here is a short decimal: Z3 (README, "Which solver")
    assert choose(encoding.model)[0] == ("cpsat" if exact else "z3")


def test_a_euclidean_objective_withdraws_the_claim(seed_world) -> None:
    encoding = Encoding(parse_formula("F GoTo(dock)"), seed_world, 3, [])
    assert encoding.model.grid_exact
    encoding.model.minimise(encoding.euclidean_lengths(8))
    assert not encoding.model.grid_exact
    name, why = choose(encoding.model)
    assert name == "highs" and "Euclidean length cuts" in why
