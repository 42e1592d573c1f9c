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


PLAN_WORLD = """\
workspace: {x: [0, 6000], y: [0, 4000], walls: true}
robot: {start: [500, 500], size: 400, margin: 20}
objects:
  - {id: 1, position: [3000, 3000], approach: [0, 180]}
  - {id: 2, position: [4500, 1000], size: 300, blocks: true}
obstacles:
  - {x: [1500, 2000], y: [0, 2500]}
regions:
  z: {x: [3500, 4000], y: [2000, 3500]}
  k: {x: [2500, 3000], y: [500, 1500], keep_out: true}
  lab: {x: [5000, 6000], y: [3000, 4000]}
locations: {dock: [1000, 3500]}
"""
PLAN_ATOMS = [
    "in(z)", "in(lab)", "GoTo(dock)", "GoHome", "home", "PickUp[1]", "DropOff[1]", "DropOff[1, dock]",
    "carrying[1]", "PickUp[2]", "DropOff[2, (5500, 500)]", "theta = 90", "x <= 3000", "y >= 2000",
    "next(x) - x <= 2500", "obj[1].x >= 2000",
]  # fmt: skip


def _mission(rng: random.Random, depth: int = 0) -> str:
    if depth >= 3 or rng.random() < 0.3:
        return rng.choice(PLAN_ATOMS)
    bound = rng.choice(["", "", "[0,3]", "[1,4]"])
    kind = rng.randrange(7)
    if kind == 0:
        return f"!({_mission(rng, depth + 1)})"
    if kind == 1:
        return f"F{bound} ({_mission(rng, depth + 1)})"
    if kind == 2:
        return f"G{bound} ({_mission(rng, depth + 1)})"
    if kind == 3:
        return f"G !through({rng.choice(['z', 'lab'])}) & {_mission(rng, depth + 1)}"
    if kind == 4:
        return f"{rng.choice(['PickUp[1]', 'GoTo(dock)'])} U{rng.choice(['', '[1,3]'])} ({_mission(rng, depth + 1)})"
    operator = rng.choice(["&", "|", "->", "U"])
    return f"({_mission(rng, depth + 1)}) {operator} ({_mission(rng, depth + 1)})"


def test_planned_random_missions_pass_the_checker_or_say_why(tmp_path) -> None:
    """Random missions on a world with walls, a margin, a keep-out region and a blocking box: every run
    ends in a checked plan (0), a "no plan" (1), or a limit (3) — never a plan the checker refuses (4),
    never an internal error. The encoder and the checker are written apart; this is where they meet."""
    rng = random.Random("itmp-plan")
    spec, world = tmp_path / "m.ltl", tmp_path / "w.yaml"
    world.write_text(PLAN_WORLD)
    outcomes: dict[int, int] = {}
    for case in range(max(10, CASES // 5)):
        text = "F GoHome & " + _mission(rng) if rng.random() < 0.5 else _mission(rng)
        spec.write_text(text + "\n")
        done = run_itmp("plan", spec, world, "--time-limit", "2", "--max-horizon", "6", "-q", "--no-timing")
        outcomes[done.returncode] = outcomes.get(done.returncode, 0) + 1
        refused = done.returncode == 2 and "can only be required false" in done.stderr  # through, negated twice
        assert done.returncode in (0, 1, 3) or refused, f"case {case}: {text}\nexit {done.returncode}\n{done.stderr}"
        assert "internal error" not in done.stderr, f"case {case}: {text}\n{done.stderr}"
    assert outcomes.get(0, 0) >= 5 and outcomes.get(1, 0) >= 3, outcomes  # both answers were exercised
