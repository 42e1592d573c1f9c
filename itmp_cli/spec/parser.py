"""Text to syntax tree: the Lark grammar, the parse, and messages with carets (a did-you-mean where one
helps); the tree itself is built by transformer.py."""

from __future__ import annotations

import difflib
import functools
import re
from collections.abc import Iterable
from pathlib import Path

from lark import Lark
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError

from ..errors import SourceLocation, SpecError
from ..io_util import read_text, source_name
from . import ast
from .transformer import TextLocator, ToAst

GRAMMAR_FILE = "itmp.lark"
MAX_NESTING = 1000
"""Deepest parse tree accepted: operators nested in one another, a conjunction of n terms or a chain
of n tasks counting about n (docs/reliability.md). The command line gives the recursion that room."""
RECURSION_ROOM = 12 * MAX_NESTING
"""Python recursion limit the command line sets: each nesting level costs a few frames in the
encoder, the checker and the tree's own hashing."""


def grammar_text() -> str:
    """The grammar, which lives beside this parser (in a checkout and in the wheel alike)."""
    return (Path(__file__).parent / GRAMMAR_FILE).read_text(encoding="utf-8")


@functools.cache
def _parser() -> Lark:
    return Lark(grammar_text(), parser="lalr", propagate_positions=True, maybe_placeholders=False)


# Human spellings of the grammar's terminals that are not one keyword, for "expected ..." messages.
# Word keywords (PickUp, in, x, ...) are described by their word, read from the grammar.
_TERMINAL_NAMES = {
    "INT": "an integer",
    "NUMBER": "a number",
    "NAME": "a name",
    "ROBOT_LABEL": "a robot's line 'id: ...'",
    "COMPARATOR": "a comparison (< <= = != >= >)",
    "IFF": "'<->'",
    "IMPLIES": "'->'",
    "OR": "'|'",
    "AND": "'&'",
    "NOT": "'!'",
    "NEXT": "'X'",
    "ALWAYS": "'G'",
    "EVENTUALLY": "'F'",
    "AXIS": "'x' or 'y'",
    "$END": "end of input",
}
_WORD_END = "(?![A-Za-z0-9_])"
"""The lookahead the grammar's _WORD_END puts after every word keyword."""
_FOREIGN_OPERATORS = {
    "&&": "write & (or ∧, and)",
    "||": "write | (or ∨, or)",
    "==": "write = (one sign)",
    "=>": "write -> (or →)",
}
"""Operators of other languages, with what this one spells instead."""
_PLACE_HINT = "a place is named inside an atom: GoTo(name), at(name), in(region), DropOff[j, name]"


@functools.cache
def keywords() -> dict[str, tuple[str, ...]]:
    """Each terminal of the grammar that is (or has) a word keyword, with its words."""
    found = {}
    for terminal in _parser().terminals:
        pattern = terminal.pattern.value
        if _WORD_END in pattern:
            found[terminal.name] = tuple(re.findall(r"[A-Za-z]+", pattern.replace(_WORD_END, "")))
    return found


def _describe_terminal(name: str) -> str:
    if name in _TERMINAL_NAMES:
        return _TERMINAL_NAMES[name]
    if name in keywords():
        return " or ".join(f"'{word}'" for word in keywords()[name])
    try:
        pattern = _parser().get_terminal(name).pattern
    except KeyError:
        return name
    return f"'{pattern.value}'" if pattern.type == "str" else name


def _expected(names: set[str]) -> str:
    if "_HOME" in names:  # where an atom may start, the list would be the whole language
        return "a formula: an atom (GoTo(...), in(...), carrying[j], x <= 3, ...), '(' or an operator (!, F, G, X, ...)"
    described = sorted({_describe_terminal(n) for n in names if not n.startswith("__ANON")})
    if not described:
        return "a formula"
    if len(described) > 12:
        return "a term (" + ", ".join(described[:12]) + ", ...)"
    return ", ".join(described)


def closest(word: str, candidates: Iterable[str]) -> str | None:
    """The candidate ``word`` most likely means: the same letters in another case first, then the most
    similar spelling (ignoring case), else None (``word`` itself if it is one). Shared by every did-you-mean of the tool."""
    options = sorted(set(candidates))
    if word in options:
        return word
    same = [c for c in options if c.lower() == word.lower()]
    if same:
        return same[0]
    lowered = {c.lower(): c for c in reversed(options) if len(c) > 1}
    close = difflib.get_close_matches(word.lower(), list(lowered), n=1, cutoff=0.75)
    return lowered[close[0]] if close else None


def _did_you_mean(word: str, accepted: set[str]) -> str | None:
    """The keyword allowed where ``word`` stands that it most likely means."""
    return closest(word, (w for name in accepted for w in keywords().get(name, ())))


def _unexpected_token(e: UnexpectedToken, text: str) -> tuple[str, int]:
    """The message for a token the grammar does not allow where it stands, with a hint where one helps,
    and how many characters before the token the problem starts."""
    accepted = set(e.accepts or e.expected)
    token = e.token
    if token.type == "NAME":
        word = str(token.value)
        what = "unknown atom" if "_HOME" in accepted else "unexpected word"
        meant = _did_you_mean(word, accepted)
        if meant is not None:
            return f"{what} {word!r}; did you mean {meant!r}?", 0
        called = text[token.end_pos :].lstrip()[:1] in ("(", "[")  # a misspelt atom, not a bare place name
        hint = f" ({_PLACE_HINT})" if what == "unknown atom" and not called else ""
        return f"{what} {word!r}; expected {_expected(accepted)}{hint}", 0
    for back in (1, 0):  # '&&' fails at its second '&', '=>' at its '='
        pair = text[token.start_pos - back : token.start_pos - back + 2] if token.start_pos >= back else ""
        if pair in _FOREIGN_OPERATORS:
            return f"{pair!r} is not an operator of this language: {_FOREIGN_OPERATORS[pair]}", back
    return f"unexpected {token.value!r}; expected {_expected(accepted)}", 0


def _strip_comments(text: str) -> str:
    return "\n".join(line.split("#", 1)[0] for line in text.splitlines())


def parse_formula(text: str, path: str = "<spec>") -> ast.Formula:
    """Parse a mission text; raises SpecError with file:line:col and a caret."""
    where = TextLocator(text, path)
    if not _strip_comments(text).strip():
        raise SpecError("the spec is empty: write a formula such as 'F GoHome'", where.at(1, 1))
    try:
        tree = _parser().parse(text)
    except RecursionError:
        raise SpecError("the formula is nested too deeply", where.at(1, 1)) from None
    except UnexpectedCharacters as e:
        raise SpecError(
            f"unexpected character {text[e.pos_in_stream]!r}; expected {_expected(set(e.allowed or ()))}",
            where.at(e.line, e.column),
        ) from None
    except UnexpectedEOF as e:
        last = len(where.lines)
        raise SpecError(
            f"unexpected end of input; expected {_expected(set(e.expected))}",
            where.at(last, len(where.lines[-1]) + 1),
        ) from None
    except UnexpectedToken as e:
        if e.token.type == "$END":
            last = len(where.lines)
            raise SpecError(
                f"unexpected end of input; expected {_expected(set(e.accepts or e.expected))}",
                where.at(last, len(where.lines[-1].rstrip()) + 1),
            ) from None
        message, back = _unexpected_token(e, text)
        raise SpecError(message, where.at(e.line, e.column - back)) from None
    except UnexpectedInput as e:  # any other lexer or parser complaint
        raise SpecError(f"syntax error: {e}", where.at(getattr(e, "line", 1), getattr(e, "column", 1))) from None
    depth = _depth(tree)
    if depth > MAX_NESTING:
        raise SpecError(
            f"the formula nests {depth} levels deep; at most {MAX_NESTING} are allowed (a conjunction or a chain "
            "of n parts is about n levels)",
            SourceLocation(path, 1, 1),  # the whole formula: no line to quote
        )
    try:
        formula = ToAst(where).transform(tree)
    except VisitError as e:
        if isinstance(e.orig_exc, SpecError):
            raise e.orig_exc from None
        raise
    except RecursionError:
        raise SpecError("the formula is nested too deeply", where.at(1, 1)) from None
    _only_negated_through(formula, where)
    return formula


def _only_negated_through(formula: ast.Formula, where: TextLocator) -> None:
    """``through(r)`` may only be required false: the side rule encodes "the step keeps out of r"
    soundly, but no linear rows say "the segment meets r" (docs/semantics.md, "Keep-out")."""
    stack, seen = [(formula, True)], set()
    while stack:
        node, positive = stack.pop()
        if (node, positive) in seen:
            continue
        seen.add((node, positive))
        match node:
            case ast.Through(region) if positive:
                line, column = _first_word(where, "through")
                raise SpecError(
                    f"through({region}) can only be required false, as in 'G !through({region})' (keep every step out "
                    f"of {region}); to visit {region}, write 'F in({region})'",
                    where.at(line, column),
                )
            case ast.Not(arg):
                stack.append((arg, not positive))
            case ast.Implies(left, right):
                stack += [(left, not positive), (right, positive)]
            case ast.Iff(left, right):  # both polarities: a through below it would be required true somewhere
                stack += [(left, True), (left, False), (right, True), (right, False)]
            case ast.Unary(arg):
                stack.append((arg, positive))
            case ast.Binary(left, right):
                stack += [(left, positive), (right, positive)]


def _first_word(where: TextLocator, word: str) -> tuple[int, int]:
    for number, line in enumerate(where.lines, start=1):
        column = line.split("#", 1)[0].find(word)
        if column >= 0:
            return number, column + 1
    return 1, 1


def _depth(tree) -> int:
    """The parse tree's depth, counted without recursion (the tree may be deeper than Python's stack)."""
    deepest, stack = 0, [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        deepest = max(deepest, depth)
        stack.extend((child, depth + 1) for child in getattr(node, "children", ()) if hasattr(child, "children"))
    return deepest


_WORLD_KEY = re.compile(r"^\s*\{?\s*['\"]?workspace['\"]?\s*:", re.MULTILINE)
"""A top-level ``workspace:`` key: the sign of a world file given where the mission belongs."""


def load_formula(path: str | Path) -> ast.Mission:
    """Read and parse a mission file, or standard input for ``-``."""
    source = source_name(path)
    text = read_text(path, "the spec", SpecError)
    try:
        return ast.Mission(parse_formula(text, source), source, text)
    except SpecError:
        if _WORLD_KEY.search(text):
            raise SpecError(
                "the first argument looks like a world file (YAML with 'workspace'); the order is SPEC WORLD",
                SourceLocation(source, 0, 0),
            ) from None
        raise
