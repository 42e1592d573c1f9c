"""The runner that ``itmp batch`` and ``itmp bench`` share: skip what is finished, hand the rest to an
engine, store each outcome the moment it arrives, and stop cleanly on Ctrl-C or SIGTERM.

What it runs is a ``Job`` (job.py: a mission to plan, a benchmark run to time). Where outcomes go
is a ``Folder``: each command says how its results are laid out and how its messages speak (batch:
batch/results.py; bench: bench/runs.py), and the runner does the rest: the lock, resume by key,
progress, the messages.

Resume keys: beside its result, each job's key (a hash of everything that decides its result) is
kept in ``keys/NAME.key``, written after the result. A job is finished when its result is there and
its key file holds its present key: a job whose inputs changed under the same name runs again.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Generic, TypeVar

from ..errors import InputError, Terminated
from ..io_util import write_atomic
from .job import Job

ENGINES = ("local", "dask")


def check_engine(engine: str, scheduler: str | None) -> None:
    """The engine options of a command line, checked before any work: a known engine, a scheduler only for Dask."""
    if engine not in ENGINES:
        raise InputError(f"--engine {engine}: choose one of {', '.join(ENGINES)}")
    if scheduler is not None and engine != "dask":
        raise InputError("--scheduler needs --engine dask")


J = TypeVar("J", bound=Job)
R = TypeVar("R")


@dataclass(frozen=True)
class Options:
    engine: str = "local"
    jobs: int = 1
    scheduler: str | None = None
    force: bool = False
    """Run every job again, finished or not."""
    retry_failed: bool = False
    """Run again the jobs whose result is a failure."""
    progress: bool = False


@dataclass
class Report:
    total: int
    skipped: int = 0
    planned: int = 0
    """Jobs run now whose outcome is not a failure."""
    failed: int = 0
    """Jobs whose result is a failure, this run's and earlier ones'."""
    stale: int = 0
    """Results found whose key is not their job's: run again."""
    interrupted: bool = False

    @property
    def exit_code(self) -> int:
        """0 when no job failed, 1 when some did (bad input never gets this far: 2)."""
        return 1 if self.failed else 0


class Folder(Generic[J, R]):
    """A results folder, as the runner sees it; a command's subclass says where its results go.

    One process at a time may write a folder (a lock file says so).
    """

    command: str
    """Prefix of every message: "itmp batch"."""
    option: str
    """The option that names the folder, for messages: "-o"."""
    plural: str
    """What the jobs are, for messages: "missions"."""
    again: str
    """What ``--force`` does, for the message on skipped jobs: "plans them again"."""
    verb: str
    """The progress bar's label: "planning"."""
    failures: str
    """The progress bar's count of failed outcomes: "without a plan"."""
    resumable = True
    """Whether the folder outlives the run (a bench without ``--runs`` keeps its runs in a temporary one)."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.keys = folder / "keys"

    def subfolders(self) -> list[Path]:
        return []

    def kind(self, name: str) -> str | None:
        """``done`` or ``failed`` for a job with a result file, whatever its key; None for one without."""
        raise NotImplementedError

    def write(self, job: J, outcome: R) -> None:
        """Store an outcome (atomically); the runner records the job's key after it."""
        raise NotImplementedError

    def failed(self, outcome: R) -> bool:
        raise NotImplementedError

    def describe(self, outcome: R) -> tuple[str, float]:
        """Status and wall-clock seconds of an outcome, for the progress lines."""
        raise NotImplementedError

    @contextlib.contextmanager
    def journal(self) -> Iterator[None]:
        """Held open while the jobs run (batch: the summary it appends to)."""
        yield

    def close(self, jobs: list[J]) -> None:
        """At the end of a run, interrupted or not (batch: the summary rewritten whole)."""

    def summary_line(self, report: Report) -> str:
        raise NotImplementedError

    @contextlib.contextmanager
    def opened(self) -> Iterator[None]:
        if self.folder.exists() and not self.folder.is_dir():
            raise InputError(f"{self.option} {self.folder}: is a file, not a folder")
        try:
            for folder in (*self.subfolders(), self.keys):
                folder.mkdir(parents=True, exist_ok=True)
            lock = open(self.folder / ".lock", "w")  # noqa: SIM115 (held for the whole run)
        except OSError as e:
            raise InputError(f"{self.option} {self.folder}: cannot write there: {e.strerror}") from None
        with lock:
            try:
                import fcntl

                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except ImportError:  # no advisory locks on this system: the rule is then the user's
                pass
            except OSError:
                raise InputError(f"{self.option} {self.folder}: another {self.command} is writing there") from None
            yield

    def finished(self, job: J) -> str | None:
        """The kind of a job's result when it is of the job's present inputs, else None."""
        kind = self.kind(job.name)
        return kind if kind is not None and self.key_of(job.name) == job.key else None

    def key_of(self, name: str) -> str | None:
        try:
            return (self.keys / f"{name}.key").read_text(encoding="utf-8").strip()
        except OSError:
            return None

    def record(self, job: J, outcome: R) -> None:
        """The result, then its key, then (batch) its summary line, with Ctrl-C and SIGTERM held until all
        are written, so an interrupt never leaves a result that the summary lacks. Should the process die
        between them anyway, the order keeps it safe: a result with an old key (or none) is done again,
        never an old result taken for the new key."""
        with _signals_held():
            self.write(job, outcome)
            write_atomic(self.keys / f"{job.name}.key", job.key + "\n")


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Ctrl-C and SIGTERM wait while the block runs, then take their course. Python's handlers are
    swapped, not the signal mask: the mask is per thread, and a signal another thread takes (Dask's
    event loop) would still run the handler in the main thread mid-block. A no-op off the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = {s: signal.signal(s, lambda signum, _frame: caught.append(signum)) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if caught:
            signal.raise_signal(caught[0])


def run_jobs(
    jobs: list[J],
    store: Folder[J, R],
    options: Options,
    say: Callable[[str], None],
    warm_up: Callable[[], None] | None = None,
) -> Report:
    """Run the unfinished ``jobs`` into ``store``. KeyboardInterrupt and Terminated go on after the engine
    has ended its workers and the store is closed, with nothing finished lost. ``warm_up`` (a
    module-level function: it is pickled) runs once in each local worker before its first job."""
    report = Report(len(jobs))
    with store.opened():
        todo = []
        for job in jobs:
            kind = store.finished(job)
            if kind is None or options.force or (kind == "failed" and options.retry_failed):
                todo.append(job)
                report.stale += kind is None and store.kind(job.name) is not None
            else:
                report.skipped += 1
                report.failed += kind == "failed"
        if report.skipped:
            say(
                f"{store.command}: {report.skipped} of {len(jobs)} {store.plural} finished before; "
                f"skipped (--force {store.again})"
            )
        if report.stale:
            say(
                f"{store.command}: {report.stale} of {len(jobs)} {store.plural} have a result of other inputs "
                "(the resume key differs): run again"
            )
        try:
            with terminate_raises(), store.journal(), _progress(options, len(todo), store, say) as advance:

                def deliver(job: J, outcome: R) -> None:
                    store.record(job, outcome)
                    failed = store.failed(outcome)
                    report.planned += not failed
                    report.failed += failed
                    advance(job, outcome)

                if todo:
                    _engine_run(todo, options, deliver, warm_up)
        except (KeyboardInterrupt, Terminated):
            report.interrupted = True
            raise
        finally:
            store.close(jobs)
            if report.interrupted:
                done = sum(store.finished(j) is not None for j in jobs)
                kept = "kept; run again to resume" if store.resumable else "not kept"
                say(f"{store.command}: stopped; {done} of {len(jobs)} {store.plural} finished and {kept}")
    say(store.summary_line(report))
    return report


def _engine_run(todo: list[J], options: Options, deliver: Callable[[J, R], None], warm_up: Callable[[], None] | None) -> None:
    if options.engine == "dask":
        from . import dask_engine

        dask_engine.run(todo, options.jobs, options.scheduler, deliver)
    else:
        from . import local

        local.run(todo, options.jobs, deliver, warm_up)


@contextlib.contextmanager
def terminate_raises() -> Iterator[None]:
    """For the duration, SIGTERM raises Terminated in the main thread, so ``finally`` blocks run: ``kill
    PID`` stops a run as Ctrl-C does, with its workers ended, and a worker ends the child it started.
    Elsewhere nothing changes (signals reach the main thread only)."""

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
def _progress(options: Options, total: int, store: Folder[J, R], say: Callable[[str], None]) -> Iterator[Callable[[J, R], None]]:
    """Progress on stderr when the command line asks for it: a rich bar with the ETA on a terminal; in
    a log (``--progress`` with stderr redirected, where a bar would show only at the end), a line per
    job with the same count and ETA."""
    if not options.progress or total == 0:
        yield lambda _job, _outcome: None
        return
    if not sys.stderr.isatty():
        started, done = time.monotonic(), 0

        def line(job: J, outcome: R) -> None:
            nonlocal done
            done += 1
            eta = (time.monotonic() - started) / done * (total - done)
            status, seconds = store.describe(outcome)
            say(f"{store.command}: [{done}/{total}] {job.name}: {status} ({seconds:.2f} s); ETA {eta:.0f} s")

        yield line
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    failed = 0
    columns = (
        TextColumn(store.verb),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[failed]} " + store.failures),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=Console(stderr=True)) as bar:
        job_bar = bar.add_task(store.verb, total=total, failed=0)

        def advance(job: J, outcome: R) -> None:
            nonlocal failed
            failed += store.failed(outcome)
            bar.update(job_bar, advance=1, failed=failed)

        yield advance
