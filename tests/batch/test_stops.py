"""itmp batch records a search the time limit stopped, and what each plan's proof covers (optimality, bound,
gap), in the summary and in the line per mission."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from conftest import ROOT, run_itmp

from itmp_cli.bench.scenarios import generate, write


def test_a_stopped_search_and_the_proof_are_recorded(tmp_path: Path) -> None:
    missions = tmp_path / "missions"
    write(generate("fleet", 34), missions)  # its horizon 25 takes any solver minutes: the limit stops it
    shutil.copytree(ROOT / "specs" / "seed", missions / "seed")
    out = tmp_path / "out"
    done = run_itmp("batch", missions, "-o", out, "-j", "1", "--time-limit", "20", "--solver", "cpsat", "--progress")
    assert done.returncode == 0, done.stderr
    records = {r["mission"]: r for r in map(json.loads, (out / "summary.jsonl").read_text().splitlines())}
    fleet, seed = records["fleet-3-4"], records["seed"]
    assert (fleet["status"], fleet["stopped_by"], fleet["optimality"], fleet["bound"]) == (
        "feasible",
        "time limit",
        None,
        24780.0,
    )
    assert fleet["gap"] == round((fleet["objective"] - 24780) / fleet["objective"], 6) > 0
    assert "the time limit stopped cpsat before it proved this plan optimal" in fleet["warnings"][0]
    assert (seed["status"], seed["stopped_by"], seed["optimality"], seed["bound"], seed["gap"]) == (
        "optimal",
        None,
        "global",
        42500.0,
        0.0,
    )
    assert "fleet-3-4: feasible, stopped by the time limit (" in done.stderr
    assert "seed: optimal, global (" in done.stderr
