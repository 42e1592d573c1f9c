"""The fuzzer in the suite: a few hundred cases of each class with a fixed seed (the same cases on every
run), each of which must keep the property of run.py's ``fault``; ``python -m tests.fuzz`` runs more."""

from __future__ import annotations

import collections
import random

import pytest

from .cases import CLASSES
from .run import fault, run

CASES = {"spec": 300, "world": 300, "plan": 150, "manifest": 40, "mission": 60, "valid-world": 80}
"""Cases per class in the suite: the cheap classes (read and checked only) get more than the planned ones."""


@pytest.mark.parametrize("kind", list(CASES))
def test_no_input_ends_in_an_internal_error_or_a_refused_plan(kind: str) -> None:
    rng = random.Random(f"itmp-{kind}")
    exits: collections.Counter[int] = collections.Counter()
    for number in range(CASES[kind]):
        case = CLASSES[kind](rng)
        outcome = run(case)
        exits[outcome.exit_code] += 1
        where = f"case {number}: {case.args()}\n{case.files}\n{outcome.stderr}"
        assert fault(case, outcome) is None, where
        if case.command == "check":
            assert outcome.exit_code in (0, 2), where
        if kind == "mission":  # the fixed world holds every name the missions use: only a doubly negated through is refused
            assert outcome.exit_code != 2 or "can only be required false" in outcome.stderr, where
    if kind in ("spec", "world", "plan", "manifest"):
        assert exits[2] > CASES[kind] // 4, exits  # the mutations do break things: the errors are exercised
    if kind == "plan":
        assert exits[4] > 0 and exits[0] > 0, exits  # so do they leave plans the checker judges, valid or not
    if kind in ("mission", "valid-world"):
        assert exits[0] >= 5 and exits[1] >= 3, exits  # both answers were exercised
