"""Messages for mistakes users make: misspelt keywords and names, other languages' operators, swapped inputs."""

from __future__ import annotations

import pytest

from itmp_cli.binding import check_references
from itmp_cli.errors import SpecError
from itmp_cli.spec import ast, format_formula, parse_formula
from itmp_cli.spec.parser import closest, grammar_text, keywords
from itmp_cli.world import parse_world


def _error(text: str) -> SpecError:
    with pytest.raises(SpecError) as info:
        parse_formula(text, "m.ltl")
    return info.value


@pytest.mark.parametrize(
    "text, column, message",
    [
        # issue 13: 'Goto' was read as G + 'oto'
        ("F Goto(dock1)", 3, "unknown atom 'Goto'; did you mean 'GoTo'?"),
        ("F goto(dock1)", 3, "unknown atom 'goto'; did you mean 'GoTo'?"),
        ("F goHome", 3, "unknown atom 'goHome'; did you mean 'GoHome'?"),
        ("F GoHom", 3, "unknown atom 'GoHom'; did you mean 'GoHome'?"),
        ("F Pickup[1]", 3, "unknown atom 'Pickup'; did you mean 'PickUp'?"),
        ("F dropoff[1]", 3, "unknown atom 'dropoff'; did you mean 'DropOff'?"),
        ("G carying[1]", 3, "unknown atom 'carying'; did you mean 'carrying'?"),
        ("F IN(zone)", 3, "unknown atom 'IN'; did you mean 'in'?"),
        ("G Theta <= 90", 3, "unknown atom 'Theta'; did you mean 'theta'?"),
        ("home Or home", 6, "unexpected word 'Or'; did you mean 'or'?"),
        ("home AND home", 6, "unexpected word 'AND'; did you mean 'and'?"),
        ("g home", 1, "unknown atom 'g'; did you mean 'G'?"),
        ("PickUp[1] u GoHome", 11, "unexpected word 'u'; did you mean 'U'?"),
    ],
)
def test_misspelt_keywords_get_a_did_you_mean(text: str, column: int, message: str) -> None:
    error = _error(text)
    assert error.message == message
    assert error.location.column == column


@pytest.mark.parametrize("text", ["F Gx", "Fin(zone)", "GF home", "Xhome", "F GoToo(1, 2)", "homes"])
def test_a_keyword_is_a_whole_word(text: str) -> None:
    # Without word ends, 'Fin(zone)' read as 'F in(zone)' and 'Gx' as 'G x'.
    assert "unknown atom" in _error(text).message


def test_a_bare_place_name_gets_the_atoms_that_name_places() -> None:
    assert "GoTo(name), at(name), in(region)" in _error("F dock1").message
    assert "GoTo(name)" not in _error("F Teleport[1]").message  # a misspelt atom, not a place


@pytest.mark.parametrize(
    "text, column, hint",
    [
        ("home && home", 6, "'&&' is not an operator of this language: write & (or ∧, and)"),
        ("home||home", 5, "'||' is not an operator of this language: write | (or ∨, or)"),
        ("F (x == 3)", 6, "'==' is not an operator of this language: write = (one sign)"),
        ("home => F home", 6, "'=>' is not an operator of this language: write -> (or →)"),
    ],
)
def test_operators_of_other_languages_get_a_hint(text: str, column: int, hint: str) -> None:
    error = _error(text)
    assert error.message == hint
    assert error.location.column == column


def test_a_spaced_double_operator_is_an_ordinary_error() -> None:
    assert _error("home & & home").message.startswith("unexpected '&'; expected a formula")


@pytest.mark.parametrize(
    "unicode_text, ascii_text",
    [
        ("G x ≤ 3000", "G x <= 3000"),
        ("F (y ≥ -2 ∧ theta ≠ 90)", "F (y >= -2 & theta != 90)"),
        ("□ (obj[1].x ≤ next(obj[1].x))", "G obj[1].x <= next(obj[1].x)"),
    ],
)
def test_mathematical_comparisons_are_the_ascii_ones(unicode_text: str, ascii_text: str) -> None:
    tree = parse_formula(unicode_text)
    assert tree == parse_formula(ascii_text)
    assert format_formula(tree) == ascii_text  # formatted back in ASCII
    assert all(n.op in ast.COMPARATORS for n in tree.walk() if isinstance(n, ast.Relation))


def test_every_word_keyword_is_read_from_the_grammar() -> None:
    words = {w for ws in keywords().values() for w in ws}
    assert {"PickUp", "DropOff", "GoTo", "GoHome", "carrying", "at", "home", "in", "G", "F", "U", "Last"} <= words
    for word in words:  # each is spelt in the grammar file, the one place that names keywords
        assert f'"{word}"' in grammar_text()
        assert closest(word, words) == word


@pytest.mark.parametrize(
    "word, candidates, expected",
    [
        ("Dock1", ["dock1", "dock2"], "dock1"),
        ("DOCK1", ["Dock1", "dock1"], "Dock1"),  # several in another case: the first in sorted order
        ("dokc1", ["dock1", "shelf"], "dock1"),
        ("zzz", ["dock1", "shelf"], None),
        ("x", ["y"], None),  # one-letter names are too short to guess between
    ],
)
def test_closest(word: str, candidates: list[str], expected: str | None) -> None:
    assert closest(word, candidates) == expected


_WORLD = """
workspace: {x: [0, 10000], y: [0, 10000]}
robot: {start: [500, 500], size: 200}
locations: {dock1: [1000, 1000], dock2: [2000, 2000]}
regions: {zone: {x: [5000, 6000], y: [5000, 6000]}}
"""


@pytest.mark.parametrize(
    "text, message",
    [
        ("F GoTo(Dock1)", "unknown location 'Dock1'; did you mean 'dock1'?"),
        ("F at(dokc2)", "unknown location 'dokc2'; did you mean 'dock2'?"),
        ("F in(Zone)", "unknown region 'Zone'; did you mean 'zone'?"),
        ("F GoTo(zone)", "unknown location 'zone': 'zone' is a region: write in(zone)"),
        ("F in(dock1)", "unknown region 'dock1': 'dock1' is a location: write at(dock1)"),
        ("F GoTo(Home)", "unknown location 'Home'; did you mean 'home'?"),
        ("F GoTo(shelf)", "unknown location 'shelf' (the world's locations: dock1, dock2, and home)"),
    ],
)
def test_names_the_world_lacks_get_a_did_you_mean(text: str, message: str) -> None:
    mission = ast.Mission(parse_formula(text, "m.ltl"), "m.ltl", text)
    with pytest.raises(SpecError) as info:
        check_references(mission, parse_world(_WORLD), text)
    assert message in info.value.message
    assert info.value.location.column == text.index(message.split("'")[1]) + 1
