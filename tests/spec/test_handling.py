"""How often a mission lets each object be picked up: counted from the formula as written."""

from itmp_cli.spec.handling import pickup_limits
from itmp_cli.spec.parser import parse_formula


def test_a_chain_names_each_object_once() -> None:
    chain = "PickUp[1] U DropOff[1, (1, 2)] U PickUp[2] U DropOff[2, (3, 3)] U GoHome"
    assert pickup_limits(parse_formula(chain)) == {1: 1, 2: 1}


def test_the_larger_of_pickups_and_drops_counts() -> None:
    assert pickup_limits(parse_formula("F DropOff[5, (1, 1)] & F DropOff[5, (2, 2)] & F PickUp[5]")) == {5: 2}
    assert pickup_limits(parse_formula("F PickUp[5] & G (PickUp[5] -> x <= 3) & F PickUp[5]")) == {5: 3}


def test_a_state_atom_or_term_allows_one_pickup() -> None:
    assert pickup_limits(parse_formula("F carrying[4] & G (obj[3].x <= 5)")) == {3: 1, 4: 1}


def test_an_unnamed_object_is_absent() -> None:
    assert pickup_limits(parse_formula("F GoTo(1, 1) U GoHome")) == {}
