"""Every input that once ended in "internal error" or a refused plan (the table of issue 27 and what the
fuzzer found since), each in a folder of tests/data/regressions/ with ``case.json``: the command's arguments,
the exit code it ends in now, fragments its stderr (or, for exit 0, its stdout) must hold, and why it is kept."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from .cases import Case
from .run import fault, run

REGRESSIONS = Path(__file__).resolve().parents[1] / "data" / "regressions"
FOLDERS = sorted(p for p in REGRESSIONS.iterdir() if (p / "case.json").is_file())


@pytest.mark.parametrize("folder", FOLDERS, ids=[p.name for p in FOLDERS])
def test_an_input_that_once_failed_now_gets_its_answer(folder: Path, tmp_path: Path) -> None:
    expected = json.loads((folder / "case.json").read_text())
    files = {p.name: p.read_text(encoding="utf-8") for p in folder.iterdir() if p.name != "case.json"}
    case = Case(folder.name, expected["args"][0], files, [])
    for name in files:
        shutil.copy(folder / name, tmp_path / name)
    outcome = run(case, tmp_path, args=expected["args"])
    assert fault(case, outcome) is None, outcome.stderr
    assert outcome.exit_code == expected["exit"], outcome.stderr
    shown = outcome.stdout if expected["exit"] == 0 else outcome.stderr
    for fragment in expected["stderr"]:
        assert fragment in shown, shown
