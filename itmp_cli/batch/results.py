"""The results folder of ``itmp batch``, and the batch run over it (through the shared runner, jobs/runner.py).

Layout of ``OUT/``: ``plans/NAME.json`` (the plan, as ``itmp plan --format json --no-timing`` prints
it), ``errors/NAME.json`` (a mission without a plan: its exit code and message), ``summary.jsonl``
(a line per mission, in the manifest's order, with the times) and ``keys/NAME.key`` (the mission's
resume key, jobs/runner.py). Only this process writes there, each result atomically; while a run goes on
the summary grows a line per outcome, and at the end, interrupted or not, it is rewritten whole: one
line per finished mission.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Callable, Iterator
from dataclasses import asdict
from pathlib import Path
from typing import Any, TextIO

from ..io_util import write_atomic
from ..jobs.runner import Folder, Options, Report, run_jobs
from ..plan import dumps
from .worker import Outcome, Task, proof, warm_up


class Results(Folder[Task, Outcome]):
    """A batch's folder: a plan or an error record per mission, and the summary."""

    command = "itmp batch"
    option = "-o"
    plural = "missions"
    again = "plans them again"
    verb = "planning"
    failures = "without a plan"

    def __init__(self, folder: Path):
        super().__init__(folder)
        self.plans, self.errors = folder / "plans", folder / "errors"
        self.summary = folder / "summary.jsonl"
        self._journal: TextIO | None = None

    def subfolders(self) -> list[Path]:
        return [self.plans, self.errors]

    def kind(self, name: str) -> str | None:
        if (self.plans / f"{name}.json").is_file():
            return "done"
        return "failed" if (self.errors / f"{name}.json").is_file() else None

    @contextlib.contextmanager
    def journal(self) -> Iterator[None]:
        with self.summary.open("a", encoding="utf-8") as self._journal:
            yield
        self._journal = None

    def write(self, task: Task, outcome: Outcome) -> None:
        """The result file first (atomically), then the other kind's stale file goes, then the summary line."""
        if outcome.plan_text is not None:
            write_atomic(self.plans / f"{task.name}.json", outcome.plan_text)
            (self.errors / f"{task.name}.json").unlink(missing_ok=True)
        else:
            write_atomic(self.errors / f"{task.name}.json", dumps(error_record(task, outcome)))
            (self.plans / f"{task.name}.json").unlink(missing_ok=True)
        assert self._journal is not None, "outcomes arrive only while the journal is open"
        self._journal.write(json.dumps(summary_record(task, outcome), sort_keys=True) + "\n")
        self._journal.flush()

    def failed(self, outcome: Outcome) -> bool:
        return outcome.plan_text is None

    def describe(self, outcome: Outcome) -> tuple[str, float]:
        """The status with what the plan's proof covers (``optimal, global``) or what stopped its search."""
        said = [outcome.status]
        if outcome.optimality is not None:
            said.append(outcome.optimality)
        if outcome.stopped_by is not None:
            said.append(f"stopped by the {outcome.stopped_by}" if outcome.stopped_by == "time limit" else outcome.stopped_by)
        return ", ".join(said), outcome.seconds

    def close(self, tasks: list[Task]) -> None:
        """One line per finished mission, in the manifest's order: the latest the summary holds for it,
        or, for a result without one (a summary lost or cut), what the result file says."""
        latest: dict[str, dict[str, Any]] = {}
        if self.summary.is_file():
            for line in self.summary.read_text(encoding="utf-8", errors="replace").splitlines():
                with contextlib.suppress(json.JSONDecodeError, AttributeError, TypeError):
                    record = json.loads(line)
                    latest[record["mission"]] = record
        lines = []
        for task in tasks:
            kind = self.finished(task)
            record = latest.get(task.name)
            if kind is None:
                continue
            if record is None or (record.get("exit_code") == 0) != (kind == "done"):
                record = self.record_from_file(task, kind)
            lines.append(json.dumps(record, sort_keys=True) + "\n")
        write_atomic(self.summary, "".join(lines))

    def record_from_file(self, task: Task, kind: str) -> dict[str, Any]:
        folder = self.plans if kind == "done" else self.errors
        data = json.loads((folder / f"{task.name}.json").read_text(encoding="utf-8"))
        if kind == "done":
            outcome = Outcome(
                task.name,
                0,
                status=data["status"],
                objective=data["objective"]["value"],
                **proof(data),
                solver=data["solver"]["name"],
                horizon=data["horizon"],
            )
        else:
            outcome = Outcome(task.name, data["exit_code"], message=data["error"], status=data["status"])
        return summary_record(task, outcome)

    def summary_line(self, report: Report) -> str:
        return (
            f"itmp batch: {report.total} missions: {report.planned} planned now, {report.skipped} finished before, "
            f"{report.failed} without a plan{'' if not report.failed else ' (see ' + str(self.errors) + ')'}"
        )


def error_record(task: Task, outcome: Outcome) -> dict[str, Any]:
    """The file of a mission without a plan: no times and no worker, so it too is the same on every run."""
    return {
        "mission": task.name,
        "status": outcome.status,
        "exit_code": outcome.exit_code,
        "error": outcome.message,
        "spec": task.spec_path,
        "world": task.world_path,
    }


def summary_record(task: Task, outcome: Outcome) -> dict[str, Any]:
    record = asdict(outcome)
    del record["plan_text"], record["name"]
    record.update(mission=task.name, spec=task.spec_path, world=task.world_path, warnings=list(outcome.warnings))
    record["seconds"] = round(record["seconds"], 3)
    return record


def run_batch(tasks: list[Task], folder: Path, options: Options, say: Callable[[str], None]) -> Report:
    """Plan the unfinished missions of ``tasks`` into ``folder`` (run_jobs says what happens on
    an interrupt: nothing finished is lost)."""
    return run_jobs(tasks, Results(folder), options, say, warm_up)
