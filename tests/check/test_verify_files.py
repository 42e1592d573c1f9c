"""Hostile plan files: ``itmp verify`` reads its JSON with the limits of every input (io_util.read_json),
so depth, integer length, size, control characters and bytes that are not UTF-8 are each exit 2 with the
file and the place; and a plan's numbers are held to what its sums can take (check/trace.py)."""

from __future__ import annotations

import json

import pytest
from conftest import ROOT, SEED_SPEC, SEED_WORLD, run_itmp

from itmp_cli import io_util

SEED_PLAN = (ROOT / "tests" / "golden" / "seed.json").read_text()


def verify(tmp_path, content: str | bytes):
    plan = tmp_path / "p.json"
    plan.write_bytes(content.encode() if isinstance(content, str) else content)
    return run_itmp("verify", SEED_SPEC, SEED_WORLD, plan)


@pytest.mark.parametrize(
    "content, message",
    [
        ("[" * 10000 + "]" * 10000, "p.json:1:65: the plan: collections are nested more than 64 levels deep"),
        ('{"horizon": ' + "7" * 5000 + "}", "p.json:1:13: the plan: the integer has 5000 digits; at most 18 are allowed"),
        ('{"horizon": -Infinity}', "p.json:1:13: the plan: -Infinity is not a JSON number"),
        ('{\n  "status": "ok\x01"}', "p.json:2:16: the plan holds a control character (U+0001)"),
        (b'{"status": "\xff"}', "p.json:1:13: the plan is not UTF-8 text (byte 0xff at offset 12)"),
        ('{"waypoints": [1,\n 2', "p.json:2:3: the plan is not JSON: Expecting ',' delimiter"),
        ('{"a": 1} {"b": 2}', "p.json:1:10: the plan is not JSON: Extra data"),
    ],
)
def test_a_hostile_plan_file_is_an_input_error_at_its_place(tmp_path, content: str | bytes, message: str) -> None:
    done = verify(tmp_path, content)
    assert done.returncode == 2 and message in done.stderr, done.stderr
    assert done.stderr.startswith("error: ") and "internal error" not in done.stderr


def test_a_plan_file_over_the_size_limit_is_not_read(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(io_util, "MAX_INPUT_BYTES", 1000)
    done = verify(tmp_path, SEED_PLAN)
    assert done.returncode == 2 and "p.json: the plan is larger than 1,000 bytes, too large to be an input" in done.stderr


def test_a_long_line_is_located_without_being_quoted(tmp_path) -> None:
    done = verify(tmp_path, "[" * 10000 + "]" * 10000)
    assert done.returncode == 2 and len(done.stderr) < 300


def test_numbers_beyond_what_the_checker_sums_are_a_format_violation(tmp_path) -> None:
    plan = json.loads(SEED_PLAN)
    plan["waypoints"][5]["x"] = 1e308
    done = verify(tmp_path, json.dumps(plan))
    assert done.returncode == 4 and "waypoint 5: x must be a finite number within ±1e+15, got 1e+308" in done.stderr


def test_the_seed_plan_still_verifies(tmp_path) -> None:
    assert verify(tmp_path, SEED_PLAN).returncode == 0
