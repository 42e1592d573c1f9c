"""Syntax tree to canonical ASCII text, with the fewest parentheses that keep the meaning.

``parse_formula(format_formula(f)) == f`` for every tree the parser builds.
"""

from __future__ import annotations

from collections.abc import Sequence

from . import ast

# Binding strength, loosest first; matches grammar/itmp.lark.
_IFF, _IMPLIES, _OR, _AND, _TEMPORAL, _UNARY, _ATOM = range(7)


def format_number(value: float) -> str:
    """Shortest exact spelling: integers without a decimal point, up to 10^16; beyond, Python's
    exponent form (``1e+308``, not 309 digits)."""
    if float(value).is_integer() and abs(value) < 1e16:
        return str(int(value))
    return repr(float(value))


def format_point(p: Sequence[float]) -> str:
    """``(x, y)`` with the numbers spelled as in formulas, rounded to the 3 decimals plans print."""
    return f"({format_number(round(p[0], 3))}, {format_number(round(p[1], 3))})"


def _format_target(target: ast.Target, parens: bool) -> str:
    if isinstance(target, str):
        return target
    text = f"{format_number(target.x)}, {format_number(target.y)}"
    return f"({text})" if parens else text


def _format_bound(bound: ast.Bound | None) -> str:
    return "" if bound is None else f"[{bound.lo}, {bound.hi}]"


def format_term(term: ast.LinTerm) -> str:
    parts: list[str] = []
    for var, coef in term.coefs:
        sign = "-" if coef < 0 else "+"
        magnitude = abs(coef)
        body = str(var) if magnitude == 1 else f"{format_number(magnitude)} * {var}"
        parts.append(f"{sign} {body}")
    if term.const != 0 or not parts:
        sign = "-" if term.const < 0 else "+"
        parts.append(f"{sign} {format_number(abs(term.const))}")
    text = " ".join(parts)
    return text[2:] if text.startswith("+ ") else "-" + text[2:]


def _atom_text(f: ast.Formula) -> str | None:
    text = _bare_atom_text(f)
    robot = getattr(f, "robot", None) if isinstance(f, ast.ROBOT_ATOMS) else None
    return text if text is None or robot is None else f"{text}@{robot}"


def _bare_atom_text(f: ast.Formula) -> str | None:
    match f:
        case ast.Const(value):
            return "true" if value else "false"
        case ast.PickUp(obj):
            return f"PickUp[{obj}]"
        case ast.DropOff(obj, None):
            return f"DropOff[{obj}]"
        case ast.DropOff(obj, target):
            return f"DropOff[{obj}, {_format_target(target, parens=True)}]"
        case ast.GoTo(target):
            return f"GoTo({_format_target(target, parens=False)})"
        case ast.GoHome():
            return "GoHome"
        case ast.Carrying(obj):
            return f"carrying[{obj}]"
        case ast.At(target):
            return f"at({_format_target(target, parens=False)})"
        case ast.Home():
            return "home"
        case ast.In(region):
            return f"in({region})"
        case ast.Through(region):
            return f"through({region})"
        case ast.Relation(lhs, op, rhs):
            return f"{format_term(lhs)} {op} {format_term(rhs)}"
    return None


_UNARY_SPELLING = {ast.Not: "!", ast.Next: "X ", ast.Prev: "Y ", ast.Last: "Last "}
_BINARY = {
    ast.Iff: ("<->", _IFF, "left"),
    ast.Implies: ("->", _IMPLIES, "right"),
    ast.Or: ("|", _OR, "left"),
    ast.And: ("&", _AND, "left"),
    ast.Until: ("U", _TEMPORAL, "right"),
    ast.Since: ("S", _TEMPORAL, "right"),
}


def _format(f: ast.Formula, context: int) -> str:
    atom = _atom_text(f)
    if atom is not None:
        level, text = _ATOM, atom
    elif isinstance(f, (ast.Always, ast.Eventually)):
        op = "G" if isinstance(f, ast.Always) else "F"
        level, text = _UNARY, f"{op}{_format_bound(f.bound)} {_format(f.arg, _UNARY)}"
    elif isinstance(f, ast.Unary):
        level, text = _UNARY, _UNARY_SPELLING[type(f)] + _format(f.arg, _UNARY)
    elif isinstance(f, ast.Binary):
        symbol, level, assoc = _BINARY[type(f)]
        bound = getattr(f, "bound", None)
        # Operands of U and S are unary-level: 'a & b U c' means 'a & (b U c)'.
        left_ctx = level + 1 if assoc == "right" or level == _TEMPORAL else level
        right_ctx = level + 1 if assoc == "left" else level
        if level == _TEMPORAL:
            left_ctx = _UNARY
        text = f"{_format(f.left, left_ctx)} {symbol}{_format_bound(bound)} {_format(f.right, right_ctx)}"
    else:
        raise TypeError(f"cannot format {f!r}")
    return f"({text})" if level < context else text


def _format_grouped(f: ast.Formula, top: bool) -> str:
    """Every operator's operands in parentheses unless they are atoms other than relations, so the grouping
    shows without knowing the precedence: ``G x <= 3000`` is ``G (x <= 3000)``."""
    atom = _atom_text(f)
    if atom is not None:
        return f"({atom})" if isinstance(f, ast.Relation) and not top else atom
    if isinstance(f, (ast.Always, ast.Eventually)):
        op = "G" if isinstance(f, ast.Always) else "F"
        text = f"{op}{_format_bound(f.bound)} {_format_grouped(f.arg, False)}"
    elif isinstance(f, ast.Unary):
        text = _UNARY_SPELLING[type(f)] + _format_grouped(f.arg, False)
    elif isinstance(f, ast.Binary):
        bound = _format_bound(getattr(f, "bound", None))
        text = f"{_format_grouped(f.left, False)} {_BINARY[type(f)][0]}{bound} {_format_grouped(f.right, False)}"
    else:
        raise TypeError(f"cannot format {f!r}")
    return text if top else f"({text})"


def format_formula(f: ast.Formula, parens: bool = False) -> str:
    """The canonical text; with ``parens``, every operator's operands grouped explicitly (``itmp check --parens``)."""
    return _format_grouped(f, True) if parens else _format(f, _IFF)
