"""No test asserts on wall time: on a shared machine such a test fails at random and blocks every
submission (issue 26). A clock read may drive a loop that waits for an event; it must not be compared in
an ``assert`` with anything but another clock read (which only orders two events), directly or through a
name computed from it in the same function. CPU time (``process_time``, a child's ``resource`` usage) is
not wall time and stays allowed."""

from __future__ import annotations

import ast
from pathlib import Path

TESTS = Path(__file__).resolve().parent
CLOCKS = {"time", "time_ns", "monotonic", "monotonic_ns", "perf_counter", "perf_counter_ns"}
"""Functions of ``time`` that read the wall clock."""


def _reads_clock(node: ast.AST, tainted: set[str]) -> bool:
    """Whether ``node`` calls a wall clock or uses a name computed from one."""
    for sub in ast.walk(node):
        if isinstance(sub, ast.Call):
            func = sub.func
            name = func.attr if isinstance(func, ast.Attribute) else func.id if isinstance(func, ast.Name) else None
            if name in CLOCKS and not (isinstance(func, ast.Attribute) and _is_not_time(func.value)):
                return True
        if isinstance(sub, ast.Name) and sub.id in tainted:
            return True
    return False


def _is_not_time(owner: ast.AST) -> bool:
    """``x.time()`` is a clock only on the ``time`` module (or an unknown owner named like it)."""
    return isinstance(owner, ast.Name) and owner.id not in ("time", "_time")


def _targets(node: ast.AST) -> list[str]:
    """The names a statement computes: assigned, or a collection a value is added to (``seen.append(...)``)."""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and isinstance(node.func.value, ast.Name):
        return [node.func.value.id] if node.func.attr in ("append", "extend", "add", "insert") else []
    if isinstance(node, ast.Assign):
        return [n.id for t in node.targets for n in ast.walk(t) if isinstance(n, ast.Name)]
    if isinstance(node, ast.AugAssign | ast.AnnAssign | ast.NamedExpr) and isinstance(node.target, ast.Name):
        return [node.target.id]
    return []


def timed_assertions(source: str) -> list[int]:
    """The lines of ``assert`` statements whose comparison involves the wall clock."""
    tree = ast.parse(source)
    found = []
    scopes = [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)] + [tree]
    for scope in scopes:
        tainted: set[str] = set()
        while True:  # to a fixed point: a name may be computed from one assigned further down the walk
            before = len(tainted)
            for node in ast.walk(scope):
                value = node if isinstance(node, ast.Call) else getattr(node, "value", None)
                if _targets(node) and value is not None and _reads_clock(value, tainted):
                    tainted.update(_targets(node))
            if len(tainted) == before:
                break
        for node in ast.walk(scope):
            if isinstance(node, ast.Assert):
                for compare in (c for c in ast.walk(node.test) if isinstance(c, ast.Compare)):
                    timed = [_reads_clock(side, tainted) for side in (compare.left, *compare.comparators)]
                    if any(timed) and not all(timed):  # a time against a number: a duration asserted
                        found.append(node.lineno)
    return sorted(set(found))


def test_no_test_asserts_on_wall_time() -> None:
    offenders = [
        f"{path.relative_to(TESTS.parent)}:{line}"
        for path in sorted(TESTS.rglob("*.py"))
        for line in timed_assertions(path.read_text(encoding="utf-8"))
    ]
    assert offenders == [], "assertions on wall time (assert behaviour, or CPU time, instead): " + ", ".join(offenders)


def test_the_check_finds_what_it_is_for() -> None:
    timed = """
import time
from time import perf_counter

def test_direct():
    started = time.monotonic()
    run()
    assert time.monotonic() - started < 3.5

def test_through_names():
    t0 = perf_counter()
    run()
    elapsed = perf_counter() - t0
    took = elapsed * 1000
    assert took <= 10

def test_waiting_is_fine():
    deadline = time.monotonic() + 60
    while not ready() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert ready(), "never ready"
    assert process_time() < 5  # CPU time

def test_ordering_is_fine():
    fired = []
    handler = lambda: fired.append(time.monotonic())
    stopped = time.monotonic()
    assert fired and stopped >= fired[0]
"""
    assert timed_assertions(timed) == [8, 15]
