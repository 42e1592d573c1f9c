"""docs/output.md shows what the tool prints: its examples are run and compared as text, and every
key the JSON holds has a line in the doc's key table."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from conftest import ROOT, SEED_SPEC, SEED_WORLD, run_itmp

DOC = (ROOT / "docs" / "output.md").read_text(encoding="utf-8")


def _block(section: str) -> str:
    """The first fenced block of a section of the doc."""
    text = DOC[DOC.index(f"## {section}") :]
    found = re.search(r"```[a-z]*\n(.*?)```", text, re.DOTALL)
    assert found, section
    return found.group(1)


@pytest.fixture(scope="module")
def pick_spec(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("doc") / "pick.ltl"
    path.write_text("F PickUp[1]\n", encoding="utf-8")
    return path


@pytest.mark.parametrize("section, fmt", [("JSON", "json"), ("CSV", "csv")])
def test_the_pick_up_example_is_printed_as_shown(pick_spec: Path, section: str, fmt: str) -> None:
    done = run_itmp("plan", pick_spec, SEED_WORLD, "--format", fmt, "--no-timing")
    assert done.returncode == 0, done.stderr
    assert done.stdout == _block(section)


def test_the_table_example_is_printed_as_shown() -> None:
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, "--horizon", "12", "--no-timing")
    assert done.returncode == 0, done.stderr
    assert done.stdout == _block("Table")


def test_every_printed_key_is_in_the_key_table(pick_spec: Path) -> None:
    data = json.loads(run_itmp("plan", pick_spec, SEED_WORLD, "--format", "json").stdout)  # with timing
    documented = set(re.findall(r"^\| `([^`]+)`", DOC, re.MULTILINE))
    documented |= {f"objective.{k}" for k in ("gap", "rounds")}  # one line names both
    assert set(data) - {"objective", "waypoints"} <= documented  # those two by their keys:
    assert {f"objective.{k}" for k in data["objective"]} <= documented
    assert {
        f"waypoints[k].{k}" for k in data["waypoints"][0] if k not in ("k", "y", "theta")
    } <= documented  # k: `waypoints[k]`; `.x`, `.y`, `.theta` share a line
    table = DOC[DOC.index("| key | meaning |") :]
    assert all(f"`{k}`" in table for k in data["solver"])  # build_ms, solve_ms, chosen_by, name, used
