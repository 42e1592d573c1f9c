"""One case run through the command line, in this process, and the judgement of its outcome."""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from typer.testing import CliRunner

from itmp_cli.cli import app

from .cases import Case


@dataclass(frozen=True)
class Outcome:
    exit_code: int
    stderr: str
    stdout: str = ""
    mission_errors: tuple[tuple[int, str], ...] = ()
    """``itmp batch``: each failed mission's exit code and message, from the results folder."""


def write(case: Case, folder: Path) -> None:
    for name, text in case.files.items():
        (folder / name).write_text(text, encoding="utf-8", errors="surrogatepass")


def run(case: Case, folder: Path | None = None, args: list[str] | None = None) -> Outcome:
    """Run ``case`` in ``folder`` (a fresh temporary one by default), as ``itmp`` with its arguments (or ``args``)."""
    if folder is None:
        with tempfile.TemporaryDirectory(prefix="itmp-fuzz-") as tmp:
            return run(case, Path(tmp), args)
    write(case, folder)
    before = Path.cwd()
    os.chdir(folder)
    try:
        result = CliRunner().invoke(app, args or case.args(), catch_exceptions=False)
    finally:
        os.chdir(before)
    errors = folder / "out" / "errors"
    records = [json.loads(p.read_text()) for p in sorted(errors.glob("*.json"))] if errors.is_dir() else []
    return Outcome(result.exit_code, result.stderr, result.stdout, tuple((r["exit_code"], r["error"]) for r in records))


def fault(case: Case, outcome: Outcome) -> str | None:
    """What is wrong with an outcome, or None. Every run ends in 0, 1 or 2 (an input error says so first), or
    in 3 because a time limit ran out; never "internal error" or a traceback, never a plan the checker refuses.
    ``itmp verify``'s own verdict "the plan is invalid" is exit 4 by design, and allowed."""
    text = outcome.stderr
    if "internal error" in text or "Traceback" in text:
        return "internal error"
    if outcome.exit_code == 2 and not text.startswith("error: "):
        return "exit 2 without a message"
    allowed = outcome.exit_code in (0, 1, 2) or (outcome.exit_code == 3 and "time limit" in text)
    if case.command == "verify" and outcome.exit_code == 4 and "the plan is invalid" in text:
        allowed = True
    if outcome.exit_code == 3 and "--solver" in case.options and text.startswith("error: cpsat failed: "):
        allowed = True  # CP-SAT, asked for by name, declines a model no integer grid holds (docs/reliability.md)
    if not allowed:
        return f"exit {outcome.exit_code}"
    for code, message in outcome.mission_errors:
        if "internal error" in message or code == 4 or (code == 3 and "time limit" not in message):
            return f"a mission of the batch ended in {code}: {message}"
    return None
