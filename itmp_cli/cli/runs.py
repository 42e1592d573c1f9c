"""The commands that run many jobs, ``itmp batch`` (docs/batch.md) and ``itmp bench``: options in, the
jobs runner (jobs/) run, the report out."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import typer

from ..errors import InputError
from .terminal import emit, reported, say, seconds, shows_progress, silent


def bench(
    family: list[str] | None = typer.Option(
        None,
        "--family",
        help="Scenario family (repeatable): seed, passages, maze, clutter, pickdrop, pickdrop-any, fleet (size RM: R robots, M tasks), polygons (size PV), realmap (docs/benchmarks.md).",
    ),
    sizes: str | None = typer.Option(None, help="Comma-separated sizes for every chosen family, e.g. 1,2,4."),
    solver: list[str] | None = typer.Option(None, "--solver", help="Solver to run (repeatable)."),
    baseline: str | None = typer.Option(
        None, help="Solver the ratio column compares against (default: cbc when it runs, else the first --solver)."
    ),
    formulation: list[str] | None = typer.Option(
        None, "--formulation", help="Formulation of docs/encoding.md, e.g. tight or slides (repeatable; default tight)."
    ),
    time_limit: float | None = typer.Option(
        None, callback=seconds, help="Seconds per run, at least 0.01 (default: the preset's)."
    ),
    always_solve: bool = typer.Option(
        False, "--always-solve", help="Call the solver in every run, even where the exact-geometry plan meets the bound."
    ),
    quick: bool = typer.Option(False, "--quick", help="The small preset, about a minute on 2 cores (the default)."),
    full: bool = typer.Option(False, "--full", help="The large preset, about 25 minutes on 2 cores."),
    output: Path | None = typer.Option(
        None, "--output", "-o", help="Also write the report as FILE.csv or FILE.json (atomically)."
    ),
    plot_file: Path | None = typer.Option(
        None, "--plot", metavar="FILE.png", help="Plot total time against size (needs matplotlib)."
    ),
    write_scenarios: Path | None = typer.Option(
        None, metavar="DIR", help="Write the chosen instances as spec and world files, and run nothing."
    ),
    runs: Path | None = typer.Option(
        None,
        metavar="DIR",
        help="Keep a result file per run in DIR; a bench run again with the same DIR skips the finished runs (resume).",
    ),
    force: bool = typer.Option(False, "--force", help="With --runs: run every run again, also the finished ones."),
    engine: str = typer.Option("local", help="local (worker processes on this machine) or dask (dask.distributed)."),
    jobs: int = typer.Option(
        1,
        "--jobs",
        "-j",
        min=1,
        help="Runs at a time, each still in its own child process. Keep 1 to time solvers: runs side by side share "
        "the cores and blur the medians.",
    ),
    scheduler: str | None = typer.Option(
        None, help="With --engine dask: a running scheduler's address [default: a LocalCluster of -j workers]."
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress on stderr."),
) -> None:
    """Plan generated scenario families with several solvers, each run in its own process, and report the times."""
    from ..bench import config as bench_config
    from ..bench import report as bench_report
    from ..bench.runs import run_bench
    from ..jobs.runner import Options, check_engine

    with reported():
        if quick and full:
            raise InputError("choose one of --quick and --full")
        check_engine(engine, scheduler)
        if force and runs is None:
            raise InputError("--force needs --runs DIR (without it no run is kept, so every run runs)")
        try:
            size_list = None if sizes is None else [int(s) for s in sizes.split(",") if s.strip()]
        except ValueError:
            raise InputError(f"--sizes needs comma-separated whole numbers, got '{sizes}'") from None
        report = silent if quiet else say
        config = bench_config.configure(
            "full" if full else "quick", family, size_list, solver, formulation, time_limit, baseline, report, always_solve
        )
        if write_scenarios is not None:
            typer.echo("\n".join(str(p) for p in bench_config.write_scenarios(config, write_scenarios)))
            return
        if output is not None:
            bench_report.report_text([], config, output)  # a bad suffix fails now, not after the runs
        if plot_file is not None:
            bench_report.require_matplotlib()
        options = Options(engine, jobs, scheduler, force, progress=not quiet)
        rows = run_bench(config, report, options, runs)
        sys.stdout.write(bench_report.render_table(rows, config))
        sys.stdout.flush()
        if output is not None:
            emit(bench_report.report_text(rows, config, output), output)
        if plot_file is not None:
            bench_report.plot(rows, plot_file)


def batch(
    manifest: Path = typer.Argument(
        ..., help="A .csv or .yaml manifest of missions, or a folder of spec/world pairs (docs/batch.md)."
    ),
    output: Path = typer.Option(..., "--output", "-o", help="Results folder (created if needed)."),
    jobs: int | None = typer.Option(None, "--jobs", "-j", min=1, help="Worker processes [default: the number of cores]."),
    engine: str = typer.Option("local", help="local (worker processes on this machine) or dask (dask.distributed)."),
    scheduler: str | None = typer.Option(
        None,
        help="With --engine dask: a running scheduler's address, e.g. tcp://host:8786 [default: a LocalCluster of -j workers].",
    ),
    force: bool = typer.Option(False, "--force", help="Plan every mission again, also those with a result."),
    retry_failed: bool = typer.Option(False, "--retry-failed", help="Plan again the missions whose result is an error."),
    objective: str | None = typer.Option(None, help="Objective of the missions whose row sets none [default: manhattan]."),
    solver: str | None = typer.Option(None, help="Solver of the missions whose row sets none [default: auto]."),
    time_limit: float | None = typer.Option(
        None, callback=seconds, help="Seconds per mission, for the rows that set none (at least 0.01)."
    ),
    progress: bool = typer.Option(
        False, "--progress", help="Progress on stderr even when stderr is no terminal (then a line per mission, not a bar)."
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress and no summary line on stderr."),
) -> None:
    """Plan many missions on worker processes or a Dask cluster: one result file each, resumable."""
    from ..batch.manifest import read_manifest
    from ..batch.results import run_batch
    from ..jobs.runner import Options, check_engine

    with reported():
        check_engine(engine, scheduler)
        defaults = {"objective": objective, "solver": solver, "time_limit": time_limit}
        tasks = read_manifest(manifest, {k: v for k, v in defaults.items() if v is not None})
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
        options = Options(engine, jobs or cores, scheduler, force, retry_failed, shows_progress(quiet, progress))
        report = run_batch(tasks, output, options, silent if quiet else say)
        raise typer.Exit(report.exit_code)
