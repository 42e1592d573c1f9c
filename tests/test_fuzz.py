"""Mutated inputs never reach "internal error": a seeded, bounded fuzz of specs and worlds.

Each case mutates the seed files (characters inserted, deleted, replaced or repeated, brackets and
numbers swapped in) and runs ``itmp check`` in process: the answer must be exit 0 or 2, with a
message, never a traceback. ``ITMP_FUZZ_CASES`` raises the number of cases for a longer run.
"""

from __future__ import annotations

import os
import random

import pytest
from conftest import SEED_SPEC, SEED_WORLD, run_itmp

CASES = int(os.environ.get("ITMP_FUZZ_CASES", "300"))
PIECES = [
    "[",
    "]",
    "{",
    "}",
    "(",
    ")",
    ",",
    ":",
    "-",
    "&",
    "|",
    "U",
    "F",
    "G",
    "!",
    "#",
    "\n",
    " ",
    "'",
    '"',
    "1e308",
    "-0",
    "nan",
    "9" * 30,
    "true",
    "null",
    "? ",
    "!!set ",
    "&a ",
    "*a",
    "\t",
    "\x00",
    "é",
    "∧",
    "□",
]


def _mutate(text: str, rng: random.Random) -> str:
    chars = list(text)
    for _ in range(rng.randint(1, 4)):
        where = rng.randrange(len(chars) + 1)
        kind = rng.random()
        if kind < 0.3 and chars:
            del chars[min(where, len(chars) - 1)]
        elif kind < 0.6:
            chars[where:where] = list(rng.choice(PIECES))
        elif kind < 0.8 and chars:
            chars[min(where, len(chars) - 1)] = rng.choice(PIECES)[0]
        else:
            start = rng.randrange(len(chars) or 1)
            chars[where:where] = chars[start : start + rng.randint(1, 12)]  # repeat a stretch
    return "".join(chars)


@pytest.mark.parametrize("which", ["spec", "world"])
def test_mutated_inputs_get_a_message_and_exit_0_or_2(tmp_path, which: str) -> None:
    rng = random.Random(f"itmp-{which}")  # seeded: the same cases on every run
    spec_text, world_text = SEED_SPEC.read_text(), SEED_WORLD.read_text()
    spec, world = tmp_path / "m.ltl", tmp_path / "w.yaml"
    outcomes: dict[int, int] = {}
    for case in range(CASES):
        spec.write_text(_mutate(spec_text, rng) if which == "spec" else spec_text, encoding="utf-8", errors="surrogatepass")
        world.write_text(_mutate(world_text, rng) if which == "world" else world_text, encoding="utf-8", errors="surrogatepass")
        done = run_itmp("check", spec, world)
        outcomes[done.returncode] = outcomes.get(done.returncode, 0) + 1
        assert done.returncode in (0, 2), f"case {case}: exit {done.returncode}\n{done.stderr}"
        assert "internal error" not in done.stderr and "Traceback" not in done.stderr, f"case {case}: {done.stderr}"
        assert done.returncode == 0 or done.stderr.startswith("error: "), f"case {case}: {done.stderr}"
    assert outcomes.get(2, 0) > CASES // 4  # the mutations do break things: the test exercises the errors
