"""The mission language: parse -> format -> parse round trips, precedence, and every error class."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from itmp_cli.errors import SpecError, WorldError
from itmp_cli.spec import ast, format_formula, load_formula, parse_formula
from itmp_cli.world import load_world

A, B, C = ast.PickUp(1), ast.Home(), ast.Carrying(2)


@pytest.mark.parametrize(
    "text, expected",
    [
        ("PickUp[1] U home U carrying[2]", ast.Until(A, ast.Until(B, C))),  # U is right-associative
        ("PickUp[1] S home S carrying[2]", ast.Since(A, ast.Since(B, C))),
        ("PickUp[1] -> home -> carrying[2]", ast.Implies(A, ast.Implies(B, C))),
        ("PickUp[1] & home & carrying[2]", ast.And(ast.And(A, B), C)),
        ("PickUp[1] | home | carrying[2]", ast.Or(ast.Or(A, B), C)),
        ("PickUp[1] <-> home <-> carrying[2]", ast.Iff(ast.Iff(A, B), C)),
        ("PickUp[1] | home & carrying[2]", ast.Or(A, ast.And(B, C))),  # & binds tighter than |
        ("PickUp[1] & home U carrying[2]", ast.And(A, ast.Until(B, C))),  # U tighter than &
        ("PickUp[1] -> home | carrying[2]", ast.Implies(A, ast.Or(B, C))),
        ("PickUp[1] <-> home -> carrying[2]", ast.Iff(A, ast.Implies(B, C))),  # <-> loosest
        ("!PickUp[1] U home", ast.Until(ast.Not(A), B)),  # unary tighter than U
        ("G PickUp[1] U home", ast.Until(ast.Always(A), B)),
        ("X Y F G Last home", ast.Next(ast.Prev(ast.Eventually(ast.Always(ast.Last(B)))))),
        ("F[2, 5] home", ast.Eventually(B, ast.Bound(2, 5))),
        ("PickUp[1] U[1, 4] home", ast.Until(A, B, ast.Bound(1, 4))),
        ("(PickUp[1] | home) & carrying[2]", ast.And(ast.Or(A, B), C)),
    ],
)
def test_precedence_and_associativity(text: str, expected: ast.Formula) -> None:
    assert parse_formula(text) == expected


@pytest.mark.parametrize(
    "ascii_text, unicode_text",
    [
        ("!home & home | home", "¬home ∧ home ∨ home"),
        ("not home and home or home", "¬home ∧ home ∨ home"),
        ("G F X home", "□ ◇ ○ home"),
        ("G F home", "[] <> home"),
        ("home -> home <-> home", "home → home ↔ home"),
    ],
)
def test_unicode_and_word_spellings(ascii_text: str, unicode_text: str) -> None:
    assert parse_formula(ascii_text) == parse_formula(unicode_text)


def test_atoms_and_terms() -> None:
    f = parse_formula("DropOff[1, (-4000, 4000.5)] & DropOff[2, dock] & GoTo(1, -2) & GoTo(dock) & at(dock) & in(zone)")
    atoms = [n for n in f.walk() if not isinstance(n, ast.And)]
    assert atoms == [
        ast.DropOff(1, ast.Point(-4000, 4000.5)),
        ast.DropOff(2, "dock"),
        ast.GoTo(ast.Point(1, -2)),
        ast.GoTo("dock"),
        ast.At("dock"),
        ast.In("zone"),
    ]
    rel = parse_formula("2 * (next(x) - x) + obj[3].y / 4 <= -theta + 1.5")
    assert isinstance(rel, ast.Relation) and rel.op == "<="
    x, nx = ast.Shifted(ast.StateVar("x")), ast.Shifted(ast.StateVar("x"), (1,))
    oy, th = ast.Shifted(ast.StateVar("obj.y", 3)), ast.Shifted(ast.StateVar("theta"))
    assert dict(rel.lhs.coefs) == {x: -2.0, nx: 2.0, oy: 0.25}
    assert dict(rel.rhs.coefs) == {th: -1.0} and rel.rhs.const == 1.5


def test_comments_and_lines() -> None:
    text = "# the seed mission\nPickUp[1]   # first\n  U DropOff[1, (-4000, 4000)]\n  U GoHome\n"
    assert format_formula(parse_formula(text)) == "PickUp[1] U DropOff[1, (-4000, 4000)] U GoHome"


@pytest.mark.parametrize(
    "text, line, column, fragment",
    [
        ("PickUp[1] U\n  DropOff[1, (-4000 4000)]", 2, 21, "expected ','"),
        ("home & & home", 1, 8, "unexpected '&'"),
        ("PickUp[1] U", 1, 12, "unexpected end of input"),
        ("F[5, 2] home", 1, 2, "inverted step bound [5, 2]"),
        ("G[-1, 2] home", 1, 2, "cannot be negative"),
        ("PickUp[1] U[0, 3] home", 1, 11, "must start at 1 or later"),
        ("x * y <= 3", 1, 1, "not linear"),
        ("x / y <= 3", 1, 1, "not linear"),
        ("x / 0 <= 3", 1, 1, "division by zero"),
        ("Teleport[1]", 1, 1, "unknown atom 'Teleport'"),
        ("home $ home", 1, 6, "unexpected character '$'"),
        ("   # only a comment\n", 1, 1, "the spec is empty"),
        ("", 1, 1, "the spec is empty"),
    ],
)
def test_errors_have_position_caret_and_expectation(text: str, line: int, column: int, fragment: str) -> None:
    with pytest.raises(SpecError) as info:
        parse_formula(text, "m.ltl")
    error = info.value
    assert error.location.line == line and error.location.column == column
    message = str(error)
    assert message.startswith(f"m.ltl:{line}:{column}: ")
    assert fragment in message
    if error.location.text:
        caret_line = message.splitlines()[-1]
        assert caret_line.index("^") == 2 + column - 1  # under the offending character


def test_not_utf8_is_an_error_with_position(tmp_path) -> None:
    path = tmp_path / "m.ltl"
    path.write_bytes(b"home &\n h\xffome")
    with pytest.raises(SpecError) as info:
        load_formula(path)
    assert (info.value.location.line, info.value.location.column) == (2, 3)
    assert "not UTF-8" in str(info.value)


def test_a_bad_byte_in_a_world_file_is_located_like_one_in_a_spec(tmp_path) -> None:
    path = tmp_path / "w.yaml"
    path.write_bytes(b"workspace: {x: [0, 10], y: [0, 10]}\nrobot: {start: [1, 1], size: 1} # \xff\n")
    with pytest.raises(WorldError) as info:
        load_world(path)
    assert (info.value.location.line, info.value.location.column) == (2, 35)
    assert "not UTF-8" in str(info.value)


# ---------------------------------------------------------------- round trips over generated trees

_numbers = st.integers(-5000, 5000).map(float) | st.sampled_from([0.5, -2.25, 1e-3])
_points = st.builds(ast.Point, _numbers, _numbers)
_targets = _points | st.sampled_from(["dock", "home", "shelf_2"])
_robots = st.none() | st.sampled_from(["r1", "r_2"])
"""An atom's robot: unqualified, or ``@r1``."""
_vars = st.builds(ast.StateVar, st.sampled_from(["x", "y", "theta"]), st.none(), _robots.map(lambda r: r or "")) | st.builds(
    ast.StateVar, st.sampled_from(["obj.x", "obj.y"]), st.integers(0, 9)
)
_terms = st.builds(
    ast.LinTerm.of,
    st.dictionaries(
        st.builds(ast.Shifted, _vars, st.lists(st.sampled_from([1, -1]), max_size=3).map(ast.shift_runs)),
        _numbers.filter(bool),
        max_size=3,
    ),
    _numbers,
)
_bounds = st.none() | st.tuples(st.integers(0, 5), st.integers(0, 5)).map(lambda t: ast.Bound(min(t), max(t)))
_atoms = st.one_of(
    st.builds(ast.Const, st.booleans()),
    st.builds(ast.PickUp, st.integers(0, 9), _robots),
    st.builds(ast.DropOff, st.integers(0, 9), st.none() | _targets.filter(lambda t: t != "home"), _robots),
    st.builds(ast.GoTo, _targets, _robots),
    st.builds(ast.GoHome, _robots),
    st.builds(ast.Carrying, st.integers(0, 9), _robots),
    st.builds(ast.At, _targets, _robots),
    st.builds(ast.Home, _robots),
    st.builds(ast.In, st.sampled_from(["zone", "dock_area"]), _robots),
    st.builds(ast.Relation, _terms, st.sampled_from(ast.COMPARATORS), _terms),
)


def _until(left: ast.Formula, right: ast.Formula, bound: ast.Bound | None) -> ast.Formula:
    if isinstance(left, ast.Task) and bound is not None and bound.lo < 1:
        bound = ast.Bound(1, max(1, bound.hi))  # the only bounds a task chain admits
    return ast.Until(left, right, bound)


_formulas = st.recursive(
    _atoms,
    lambda sub: st.one_of(
        st.builds(ast.Not, sub),
        st.builds(ast.Next, sub),
        st.builds(ast.Prev, sub),
        st.builds(ast.Last, sub),
        st.builds(ast.Always, sub, _bounds),
        st.builds(ast.Eventually, sub, _bounds),
        st.builds(ast.And, sub, sub),
        st.builds(ast.Or, sub, sub),
        st.builds(ast.Implies, sub, sub),
        st.builds(ast.Iff, sub, sub),
        st.builds(_until, sub, sub, _bounds),
        st.builds(ast.Since, sub, sub, _bounds),
    ),
    max_leaves=12,
)


@settings(max_examples=300, derandomize=True, deadline=None)
@given(_formulas)
def test_format_then_parse_is_the_identity(f: ast.Formula) -> None:
    text = format_formula(f)
    assert parse_formula(text) == f, text
    assert format_formula(parse_formula(text)) == text


@pytest.mark.parametrize("text", ["F (x <= 1e400 * 0)", "F (1e400 * x <= 0)", "F (1e300 * 1e300 * x <= 0)", "GoTo(1e999, 0)"])
def test_numbers_too_large_to_represent_are_errors(text: str) -> None:
    with pytest.raises(SpecError, match="too large"):
        parse_formula(text)


@pytest.mark.parametrize(
    "text, message",
    [
        ("F PickUp[" + "9" * 5000 + "]", "the integer has 5000 digits; at most 18 are allowed"),
        ("F carrying[" + "1" * 19 + "]", "the integer has 19 digits"),
        ("F GoHome & G x / 1e-320 <= 1", "the quotient is too large to be represented"),
        ("G 1e308 * x + 1e308 * x <= 1", "the sum is too large to be represented"),
        ("G x - 1e308 * y - 1e308 * y <= 1", "the difference is too large to be represented"),
        ("G 1e308 * x <= -1e308 * x", "the difference of the two sides is too large to be represented"),
    ],
)
def test_numbers_out_of_range_are_input_errors(text: str, message: str) -> None:
    # Regression (issue 14): these once ended as "internal error", or printed back as "inf * x + nan".
    with pytest.raises(SpecError, match=message):
        parse_formula(text)


_MATH_SPELLINGS = (("<->", "↔"), ("->", "→"), ("<=", "≤"), (">=", "≥"), ("!=", "≠"), ("&", "∧"), ("|", "∨"))


@settings(max_examples=200, derandomize=True, deadline=None)
@given(_formulas)
def test_mathematical_spellings_parse_to_the_same_tree(f: ast.Formula) -> None:
    text = format_formula(f)
    for ascii_op, math_op in _MATH_SPELLINGS:  # '<->' before '->', so each operator is replaced whole
        text = text.replace(ascii_op, math_op)
    assert parse_formula(text) == f, text
    assert format_formula(parse_formula(text)) == format_formula(f)  # formatted back in ASCII


@settings(max_examples=200, derandomize=True, deadline=None)
@given(_formulas)
def test_fully_parenthesised_text_parses_to_the_same_tree(f: ast.Formula) -> None:
    grouped = format_formula(f, parens=True)
    assert parse_formula(grouped) == f, grouped
    assert len(grouped) >= len(format_formula(f))


def test_robot_qualified_atoms_and_per_robot_lines() -> None:
    f = parse_formula("PickUp[1]@r1 U DropOff[1, dock]@r2 & x@r2 <= next(y@r1)")
    assert f.left == ast.Until(ast.PickUp(1, "r1"), ast.DropOff(1, "dock", "r2"))
    assert {v.var.robot for v, _ in f.right.lhs.coefs + f.right.rhs.coefs} == {"r1", "r2"}
    assert format_formula(f) == "PickUp[1]@r1 U DropOff[1, dock]@r2 & x@r2 <= next(y@r1)"
    lines = parse_formula("r1: F GoTo(a) & G x <= 3  # the first robot\nr2: F PickUp[1] | GoHome@r1\n")
    assert lines == ast.And(
        ast.And(
            ast.Eventually(ast.GoTo("a", "r1")),
            ast.Always(parse_formula("x@r1 <= 3")),
        ),
        ast.Or(ast.Eventually(ast.PickUp(1, "r2")), ast.GoHome("r1")),
    )
    assert ast.Mission(lines).robots() == {"r1", "r2"}
