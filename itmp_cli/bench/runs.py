"""The bench's runs: each (instance, solver, formulation) a job of the shared runner (jobs/), kept
one result file each so a bench resumes, and spread over worker processes or a Dask cluster. By
default one runs at a time, because solves side by side on a small machine distort each other's
timings. The report is read from the result files, so it does not depend on where the runs ran.
"""

from __future__ import annotations

import contextlib
import json
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from ..errors import SolverError
from ..io_util import write_atomic
from ..jobs.job import input_key, worker_id
from ..jobs.runner import Folder, Options, Report, run_jobs, terminate_raises
from .config import GOTO_MISSION, MAX_HORIZON, REFERENCE, Config
from .isolate import TIMEOUT_FACTOR, TIMEOUT_SLACK_S, run_isolated
from .report import COLUMNS, add_ratios


@dataclass(frozen=True)
class BenchRun:
    """One timed run, a job of the shared runner (jobs/runner.py): the worker that holds it starts the
    fresh child process that plans and times it (``run_isolated``), so the isolation rule holds on
    every engine."""

    family: str
    size: int
    instance: str
    solver: str
    formulation: str
    time_limit: float
    always_solve: bool
    scenario: str
    """A hash of the generated mission and world: a changed generator makes a new key."""

    noun = "benchmark run"
    doing = "running this benchmark run"

    @property
    def name(self) -> str:
        return f"{self.instance}.{self.solver}.{self.formulation}"

    @property
    def key(self) -> str:
        """Everything a run's result depends on but the machine: the instance, the choices, the limits."""
        return input_key({**asdict(self), "max_horizon": MAX_HORIZON, "timeout": [TIMEOUT_FACTOR, TIMEOUT_SLACK_S]})

    def run(self) -> dict[str, Any]:
        """The report's row; SIGTERM in a local worker ends the child with the worker (jobs/runner.py)."""
        started = time.perf_counter()
        with terminate_raises():
            measured = run_isolated(self.family, self.size, self.solver, self.formulation, self.time_limit, self.always_solve)
        return self._row(measured, time.perf_counter() - started)

    def lost(self, why: str) -> dict[str, Any]:
        return self._row({"status": "crash", "message": why}, 0.0)

    def _row(self, measured: dict[str, Any], seconds: float) -> dict[str, Any]:
        row: dict[str, Any] = {column: None for column in COLUMNS}
        row.update(measured)
        row.update(family=self.family, size=self.size, instance=self.instance, solver=self.solver)
        row.update(formulation=self.formulation, ratio=None, worker=worker_id(), wall_s=round(seconds, 3))
        return row


class RunFolder(Folder[BenchRun, dict[str, Any]]):
    """A bench's runs folder: ``runs/NAME.json`` per run (its row, the worker, the wall time with the
    child's start-up), and the runner's ``keys/``."""

    command = "itmp bench"
    option = "--runs"
    plural = "runs"
    again = "runs them again"
    verb = "running"
    failures = "timed out or crashed"

    def __init__(self, folder: Path, resumable: bool):
        super().__init__(folder)
        self.runs = folder / "runs"
        self.resumable = resumable

    def subfolders(self) -> list[Path]:
        return [self.runs]

    def kind(self, name: str) -> str | None:
        return "done" if self.read(name) is not None else None

    def read(self, name: str) -> dict[str, Any] | None:
        """A run's row, or None when it has none (a file that does not parse is no result: it runs again)."""
        try:
            data = json.loads((self.runs / f"{name}.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        return data if isinstance(data, dict) else None

    def write(self, job: BenchRun, outcome: dict[str, Any]) -> None:
        write_atomic(self.runs / f"{job.name}.json", json.dumps(outcome, indent=2, sort_keys=True) + "\n")

    def failed(self, outcome: dict[str, Any]) -> bool:
        return outcome["status"] in ("timeout", "crash")

    def describe(self, outcome: dict[str, Any]) -> tuple[str, float]:
        return outcome["status"], outcome["wall_s"]

    def summary_line(self, report: Report) -> str:
        where = f" (kept in {self.folder})" if self.resumable else ""
        return (
            f"itmp bench: {report.total} runs: {report.total - report.skipped} run now, {report.skipped} finished before{where}"
        )


def bench_runs(config: Config) -> list[BenchRun]:
    """Every instance with every formulation and solver, in the report's order."""
    from .scenarios import generate

    runs = []
    for family, size in config.instances:
        scenario = generate(family, size)
        goto = scenario.mission.strip() == GOTO_MISSION
        digest = input_key({"mission": scenario.mission, "world": scenario.world})
        for formulation in config.formulations:
            for solver in config.solvers:
                if solver != REFERENCE or goto:  # the reference models go-to missions only
                    runs.append(
                        BenchRun(family, size, scenario.name, solver, formulation, config.time_limit, config.always_solve, digest)
                    )
    return runs


def run_bench(
    config: Config, say: Callable[[str], None], options: Options | None = None, folder: Path | None = None
) -> list[dict[str, Any]]:
    """The rows of the report, read from the result files of the runs (those of ``folder`` that are
    finished and of the same inputs are kept; ``folder`` None: a temporary one), so the report is the
    same whichever engine ran them."""
    runs = bench_runs(config)
    options = options or Options(progress=True)
    with contextlib.ExitStack() as stack:
        if folder is None:
            folder = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="itmp-bench-")))
            store = RunFolder(folder, resumable=False)
        else:
            store = RunFolder(folder, resumable=True)
        run_jobs(runs, store, options, say)
        rows = []
        for run in runs:
            data = store.read(run.name)
            if data is None:
                raise SolverError(f"the result of run {run.name} is missing from {store.runs}")
            rows.append({column: data.get(column) for column in COLUMNS})
    add_ratios(rows, config.baseline)
    return rows
