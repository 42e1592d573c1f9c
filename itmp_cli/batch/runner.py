"""The results folder and the run over it: skip what is finished, hand the rest to an engine, write
each outcome the moment it arrives, and say whether every mission planned.

Layout of ``OUT/``: ``plans/NAME.json`` (the plan, as ``itmp plan --format json --no-timing`` prints
it), ``errors/NAME.json`` (a mission without a plan: its exit code and message), and
``summary.jsonl`` (a line per mission, in the manifest's order, with the times). Only this process
writes there, each result atomically; while a run goes on the summary grows a line per outcome, and
at the end, interrupted or not, it is rewritten whole: one line per finished mission.
"""

from __future__ import annotations

import contextlib
import json
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, TextIO

from ..errors import InputError, Terminated
from ..io_util import write_atomic
from ..plan import dumps
from .manifest import Task
from .worker import Outcome

ENGINES = ("local", "dask")


@dataclass(frozen=True)
class Options:
    engine: str = "local"
    jobs: int = 1
    scheduler: str | None = None
    force: bool = False
    """Plan every mission again, finished or not."""
    retry_failed: bool = False
    """Plan again the missions whose result is an error record."""
    progress: bool = False


@dataclass
class Report:
    total: int
    skipped: int = 0
    planned: int = 0
    failed: int = 0
    """Missions without a plan, this run's and earlier ones'."""
    interrupted: bool = False

    @property
    def exit_code(self) -> int:
        """0 when every mission has a plan, 1 when some have none (bad input never gets this far: 2)."""
        return 1 if self.failed else 0


class Results:
    """The results folder; one ``itmp batch`` at a time may write it (a lock file says so)."""

    def __init__(self, folder: Path):
        self.folder, self.plans, self.errors = folder, folder / "plans", folder / "errors"
        self.summary = folder / "summary.jsonl"

    @contextlib.contextmanager
    def opened(self) -> Iterator[None]:
        if self.folder.exists() and not self.folder.is_dir():
            raise InputError(f"-o {self.folder}: is a file, not a folder")
        try:
            for folder in (self.plans, self.errors):
                folder.mkdir(parents=True, exist_ok=True)
            lock = open(self.folder / ".lock", "w")  # noqa: SIM115 (held for the whole run)
        except OSError as e:
            raise InputError(f"-o {self.folder}: cannot write there: {e.strerror}") from None
        with lock:
            try:
                import fcntl

                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except ImportError:  # no advisory locks on this system: the rule is then the user's
                pass
            except OSError:
                raise InputError(f"-o {self.folder}: another itmp batch is writing there") from None
            yield

    def kind(self, name: str) -> str | None:
        """``plan``, ``error`` or None (not finished)."""
        if (self.plans / f"{name}.json").is_file():
            return "plan"
        return "error" if (self.errors / f"{name}.json").is_file() else None

    def write(self, task: Task, outcome: Outcome, journal: TextIO) -> None:
        """The result file first (atomically), then the other kind's stale file goes, then the summary line."""
        if outcome.plan_text is not None:
            write_atomic(self.plans / f"{task.name}.json", outcome.plan_text)
            (self.errors / f"{task.name}.json").unlink(missing_ok=True)
        else:
            write_atomic(self.errors / f"{task.name}.json", dumps(error_record(task, outcome)))
            (self.plans / f"{task.name}.json").unlink(missing_ok=True)
        journal.write(json.dumps(summary_record(task, outcome), sort_keys=True) + "\n")
        journal.flush()

    def rewrite_summary(self, tasks: list[Task]) -> None:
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
            kind = self.kind(task.name)
            record = latest.get(task.name)
            if kind is None:
                continue
            if record is None or (record.get("exit_code") == 0) != (kind == "plan"):
                record = self.record_from_file(task, kind)
            lines.append(json.dumps(record, sort_keys=True) + "\n")
        write_atomic(self.summary, "".join(lines))

    def record_from_file(self, task: Task, kind: str) -> dict[str, Any]:
        folder = self.plans if kind == "plan" else self.errors
        data = json.loads((folder / f"{task.name}.json").read_text(encoding="utf-8"))
        if kind == "plan":
            outcome = Outcome(
                task.name,
                0,
                status=data["status"],
                objective=data["objective"]["value"],
                solver=data["solver"]["name"],
                horizon=data["horizon"],
            )
        else:
            outcome = Outcome(task.name, data["exit_code"], message=data["error"], status=data["status"])
        return summary_record(task, outcome)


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
    """Plan the unfinished missions of ``tasks`` into ``folder``. KeyboardInterrupt and Terminated go on
    after the engine has ended its workers and the summary is rewritten, with nothing finished lost."""
    results = Results(folder)
    report = Report(len(tasks))
    with results.opened():
        todo = []
        for task in tasks:
            kind = results.kind(task.name)
            if kind is None or options.force or (kind == "error" and options.retry_failed):
                todo.append(task)
            else:
                report.skipped += 1
                report.failed += kind == "error"
        if report.skipped:
            say(f"itmp batch: {report.skipped} of {len(tasks)} missions finished before; skipped (--force plans them again)")
        try:
            with (
                _terminate_raises(),
                results.summary.open("a", encoding="utf-8") as journal,
                _progress(options, len(todo), say) as advance,
            ):

                def deliver(task: Task, outcome: Outcome) -> None:
                    results.write(task, outcome, journal)
                    report.planned += outcome.plan_text is not None
                    report.failed += outcome.plan_text is None
                    advance(outcome)

                if todo:
                    _engine_run(todo, options, deliver)
        except (KeyboardInterrupt, Terminated):
            report.interrupted = True
            raise
        finally:
            results.rewrite_summary(tasks)
            if report.interrupted:
                done = sum(results.kind(t.name) is not None for t in tasks)
                say(f"itmp batch: stopped; {done} of {len(tasks)} missions finished and kept; run again to resume")
    say(
        f"itmp batch: {len(tasks)} missions: {report.planned} planned now, {report.skipped} finished before, "
        f"{report.failed} without a plan{'' if not report.failed else ' (see ' + str(results.errors) + ')'}"
    )
    return report


def _engine_run(todo: list[Task], options: Options, deliver: Callable[[Task, Outcome], None]) -> None:
    if options.engine == "dask":
        from . import dask_engine

        dask_engine.run(todo, options.jobs, options.scheduler, deliver)
    else:
        from . import local

        local.run(todo, options.jobs, deliver)


@contextlib.contextmanager
def _terminate_raises() -> Iterator[None]:
    """SIGTERM (``kill PID``) stops the run as Ctrl-C does, with the workers ended, instead of killing
    this process and leaving them behind."""

    def terminate(signum, frame):
        raise Terminated()

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def _progress(options: Options, total: int, say: Callable[[str], None]) -> Iterator[Callable[[Outcome], None]]:
    """Progress on stderr when the command line asks for it: a rich bar with the ETA on a terminal; in
    a log (``--progress`` with stderr redirected, where a bar would show only at the end), a line per
    mission with the same count and ETA."""
    if not options.progress or total == 0:
        yield lambda _outcome: None
        return
    if not sys.stderr.isatty():
        started, done = time.monotonic(), 0

        def line(outcome: Outcome) -> None:
            nonlocal done
            done += 1
            eta = (time.monotonic() - started) / done * (total - done)
            say(f"itmp batch: [{done}/{total}] {outcome.name}: {outcome.status} ({outcome.seconds:.2f} s); ETA {eta:.0f} s")

        yield line
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    failed = 0
    columns = (
        TextColumn("planning"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[failed]} without a plan"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=Console(stderr=True)) as bar:
        job = bar.add_task("planning", total=total, failed=0)

        def advance(outcome: Outcome) -> None:
            nonlocal failed
            failed += outcome.plan_text is None
            bar.update(job, advance=1, failed=failed)

        yield advance
