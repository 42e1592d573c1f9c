"""How far in time a formula looks: what the horizon search needs to know before it solves.

Two numbers, both read off the formula alone (docs/semantics.md, "Operators"):

* ``temporal_reach``: the last instant the formula, evaluated at 0, can look at, or None when an
  unbounded operator (``G``, ``F``, unbounded ``U``, ``Last``) lets it look arbitrarily far. A plan
  of a larger horizon, cut at that instant, still satisfies the formula and is no longer; so no
  horizon above the reach can hold a better plan.
* ``patience``: the sum of the upper bounds of the bounded operators (and one step per ``X`` and
  per ``next``; the larger side only, for ``|``). A bounded operator can make a better plan need that many more steps than a worse
  one (dwelling in a region with ``G[0,4]``), so the optimum may stay flat over that many horizons
  before it improves again.
"""

from __future__ import annotations

from . import ast


def temporal_reach(f: ast.Formula) -> int | None:
    """The last instant ``f`` at 0 can depend on, or None when it is unbounded."""
    match f:
        case ast.Always(arg, bound) | ast.Eventually(arg, bound):
            inner = temporal_reach(arg)
            return None if bound is None or inner is None else bound.hi + inner
        case ast.Until(left, right, bound):
            sides = (temporal_reach(left), temporal_reach(right))
            if bound is None or None in sides:
                return None
            if isinstance(left, ast.Task):  # the task chain: T at some i >= k, unbounded (semantics.md)
                return None
            return bound.hi + max(sides)
        case ast.Last():
            return None
        case ast.Next(arg):
            inner = temporal_reach(arg)
            return None if inner is None else inner + 1
        case ast.Prev(arg) | ast.Not(arg):
            return temporal_reach(arg)
        case ast.Since(left, right, _):
            sides = (temporal_reach(left), temporal_reach(right))
            return None if None in sides else max(sides)
        case ast.Binary(left, right):
            sides = (temporal_reach(left), temporal_reach(right))
            return None if None in sides else max(sides)
        case ast.Relation(lhs, _, rhs):
            return max([0, *(_forward_shift(s) for s, _ in lhs.coefs + rhs.coefs)])
    return 0  # atoms: the instant itself (a task atom reads the step that ends there)


def patience(f: ast.Formula) -> int:
    """How many horizons past the last improvement a bounded operator can keep the optimum flat."""
    match f:
        case ast.Always(arg, bound) | ast.Eventually(arg, bound):
            return (0 if bound is None else bound.hi) + patience(arg)
        case ast.Until(left, right, bound) | ast.Since(left, right, bound):
            return (0 if bound is None else bound.hi) + patience(left) + patience(right)
        case ast.Next(arg):
            return 1 + patience(arg)
        case ast.Unary(arg):
            return patience(arg)
        case ast.Or(left, right):  # one side is enough: the flat stretch of the side the plan takes
            return max(patience(left), patience(right))
        case ast.Binary(left, right):
            return patience(left) + patience(right)
        case ast.Relation(lhs, _, rhs):
            return sum(_forward_shift(s) for s, _ in lhs.coefs + rhs.coefs)
    return 0


def _forward_shift(term: ast.Shifted) -> int:
    """At most how many instants ahead ``next(...)`` reads (``prev`` reads back, which costs no horizon)."""
    return sum(run for run in term.shifts if run > 0)
