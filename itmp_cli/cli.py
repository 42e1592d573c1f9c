"""The command line. Thin: parse options, call the library, print, map errors to exit codes.

stdout carries only the result; warnings, progress and errors go to stderr.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from . import __version__
from .errors import InputError, ItmpError, Terminated, VerificationError
from .io_util import write_atomic, write_atomic_with
from .render import FORMATS, render

if TYPE_CHECKING:
    from .spec import ast
    from .world import World

# Each command imports what it needs when it runs: `itmp --version` and `itmp check` should not pay
# for the solvers, the geometry or the planner.

app = typer.Typer(
    add_completion=False,
    rich_markup_mode=None,  # help texts hold literal brackets such as [default: ...]
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Optimized integrated task and motion planning: CLTLB(D) missions to optimal waypoint plans.",
)


def say(message: str) -> None:
    """One line on stderr, as it is: warnings, progress and errors (stdout is for the result only)."""
    sys.stderr.write(message + "\n")
    sys.stderr.flush()


def _version(value: bool) -> None:
    if value:
        typer.echo(f"itmp {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version and exit."),
) -> None:
    """itmp plans robot missions written in CLTLB(D)."""


def _format_name(name: str) -> str:
    """Validate ``--format`` while parsing, with the choices in the message."""
    if name not in FORMATS:
        raise typer.BadParameter(f"'{name}' is not one of {', '.join(FORMATS)}")
    return name


def _seconds(value: float | None) -> float | None:
    """``--time-limit``: a finite number of seconds (``nan`` and ``inf`` slip past a range check)."""
    if value is not None and not math.isfinite(value):
        raise typer.BadParameter(f"'{value}' is not a finite number of seconds")
    if value is not None and value < 0.01:
        raise typer.BadParameter(f"{value:g} s is too short: give at least 0.01")
    return value


def _solver_name(name: str) -> str:
    """Validate ``--solver`` while parsing, so a bad name is a usage error like any other option's."""
    from .backends import solver_name

    try:
        return solver_name(name)
    except InputError as e:
        raise typer.BadParameter(str(e)) from None


_MARGIN = typer.Option(
    None,
    min=0,
    help="Room kept beyond the robot's footprint from obstacles and walls, in world units (sets robot.margin; "
    "give verify the margin the plan was made with).",
)


def _load(
    spec: Path, world_path: Path | None, quiet: bool, foresee: bool = False, margin: float | None = None
) -> tuple[ast.Mission, World | None]:
    """The mission and the world (with ``--margin`` applied), references checked, warnings said; ``foresee``
    also warns of what cannot hold in the world (``itmp plan`` says it as the reasons of its "no plan")."""
    from .binding import resolved
    from .io_util import STDIN
    from .oracle.diagnose import warnings_for
    from .spec import load_formula
    from .world import load_world

    if str(spec) == STDIN and world_path is not None and str(world_path) == STDIN:
        raise InputError("only one of SPEC and WORLD can be '-' (standard input): give the other as a file")
    mission = load_formula(spec)
    world = None
    if world_path is not None:
        world = load_world(world_path)
        if margin is not None:
            world = world.with_margin(margin)
        mission = resolved(mission, world)
    if not quiet:
        for warning in warnings_for(mission, world, foresee):
            say(f"warning: {warning}")
    return mission, world


@contextlib.contextmanager
def _reported() -> Iterator[None]:
    """Turn every error into a message on stderr and its exit code; never a traceback. Formulas as deep
    as the parser accepts get the recursion room they need (spec.parser.RECURSION_ROOM)."""
    from .spec.parser import RECURSION_ROOM

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, RECURSION_ROOM))
    try:
        yield
    except ItmpError as e:
        say(f"error: {e}")
        raise typer.Exit(e.exit_code) from None
    except KeyboardInterrupt:
        say("interrupted")
        raise typer.Exit(130) from None
    except Terminated:
        say("terminated")
        raise typer.Exit(Terminated.exit_code) from None
    except (typer.Exit, typer.Abort):
        raise
    except Exception as e:  # a bug of ours: say so plainly
        if os.environ.get("ITMP_DEBUG"):
            raise
        say(f"internal error: {type(e).__name__}: {e} (set ITMP_DEBUG=1 for a traceback)")
        raise typer.Exit(3) from None
    finally:
        sys.setrecursionlimit(limit)


@app.command()
def plan(
    spec: Path = typer.Argument(..., help="Mission file (CLTLB(D) text), or - for standard input."),
    world: Path = typer.Argument(..., help="World file (YAML), or - for standard input (not both)."),
    objective: str = typer.Option(
        "manhattan",
        help="What to minimise: manhattan, euclidean, waypoints (fewest GoTo steps, then manhattan), success (likeliest "
        "to succeed, then manhattan), makespan (several robots: the last step any robot acts, then manhattan), feasible, "
        "or a comma-separated sequence solved lexicographically, e.g. waypoints,euclidean.",
    ),
    gap: float = typer.Option(0.001, help="Relative gap at which the Euclidean refinement stops."),
    formulation: str = typer.Option(
        "tight", help="Model formulation of docs/encoding.md: tight (lazy obstacles), eager, or slides (the baseline)."
    ),
    horizon: int | None = typer.Option(None, min=1, help="Fix the number of steps K instead of searching."),
    max_horizon: int | None = typer.Option(
        None, min=1, help="Largest K the automatic horizon search tries [default: 30, or the first plan's horizon if larger]."
    ),
    solver: str = typer.Option(
        "auto",
        callback=_solver_name,
        help="Solver: auto (no solver when exact geometry settles the mission, else CP-SAT for exact integer models "
        "and HiGHS for the rest), cpsat, highs, z3, cbc, or another one 'itmp solvers' lists.",
    ),
    time_limit: float | None = typer.Option(None, callback=_seconds, help="Seconds for the whole search (at least 0.01)."),
    always_solve: bool = typer.Option(
        False, "--always-solve", help="Call the solver even when the exact-geometry plan already meets the lower bound."
    ),
    format: str = typer.Option(
        "table",
        "--format",
        "-f",
        callback=_format_name,
        help="Output format: table, json, csv, nav2 (ROS 2 poses, YAML) or geojson (plan and world).",
    ),
    frame: str | None = typer.Option(None, help="nav2: the poses' header.frame_id [default: map]."),
    units: str | None = typer.Option(None, help="nav2: the world's units, m or mm; poses are in metres [default: m]."),
    output: Path | None = typer.Option(None, "--output", "-o", help="Write the result to FILE (atomically) instead of stdout."),
    export_model: Path | None = typer.Option(
        None,
        help="Write the model of the printed plan's horizon: FILE.lp or FILE.mps (cbc, highs), FILE.smt2 (z3), FILE.pb or "
        "FILE.pbtxt (cpsat); with auto, the suffix picks the format.",
    ),
    plot: Path | None = typer.Option(
        None,
        "--plot",
        metavar="FILE.png|FILE.svg",
        help="Also draw the plan as a PNG or SVG picture (needs matplotlib: the plot extra).",
    ),
    no_timing: bool = typer.Option(False, "--no-timing", help="Leave out build and solve times."),
    progress: bool = typer.Option(
        False,
        "--progress",
        help="A line per horizon on stderr (horizon, status, best value, bound, time) even when stderr is no terminal.",
    ),
    margin: float | None = _MARGIN,
    min_success: float | None = typer.Option(
        None, help="Chance constraint: the plan succeeds as planned (doors open, deadline met) with at least this probability."
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No warnings or progress on stderr."),
) -> None:
    """Plan a mission: parse, encode, solve, check, print the waypoints."""
    from .backends import exporter
    from .planning.planner import Planner, Request
    from .planning.run import plan_warnings
    from .render.plot import check_plot_path, render_plot

    with _reported():
        if format != "nav2" and (frame is not None or units is not None):
            raise InputError("--frame and --units are options of --format nav2")
        if units not in (None, "m", "mm"):
            raise InputError(f"--units is m or mm, got '{units}'")
        if frame is not None and not frame.strip():
            raise InputError("--frame needs a frame name, e.g. map")
        writer = None
        if export_model is not None:
            try:
                writer = exporter(solver, export_model.suffix)
            except InputError as e:
                raise InputError(f"{e}, got '{export_model}'") from None
        if plot is not None:
            check_plot_path(plot)
        for target, option in ((output, "-o"), (export_model, "--export-model")):
            _check_writable(target, option)  # before the solve, not after it
        started = time.monotonic()  # --time-limit counts from here: loading the files is part of the run
        mission, w = _load(spec, world, quiet, margin=margin)
        request = Request(
            objective,
            horizon,
            max_horizon,
            solver,
            time_limit,
            formulation=formulation,
            gap=gap,
            always_solve=always_solve,
            min_success=min_success,
        )
        show = not quiet and (progress or sys.stderr.isatty())
        planner = Planner(mission, w, request, (lambda msg: say(f"itmp: {msg}")) if show else None, started=started)
        result = planner.plan()
        if writer is not None and planner.chosen is not None:
            model = planner.export_model()
            try:
                write_atomic_with(export_model, lambda tmp: writer.export(model, tmp))
            except OSError as e:
                raise InputError(f"cannot write {export_model}: {e.strerror}") from None
        data = result.to_json(timing=not no_timing)
        if format == "nav2" and units is None and not quiet:
            say("warning: nav2 poses are in metres and --units was not given: the world's units are taken as metres")
        _emit(render(format, data, w, frame or "map", units or "m"), output)
        if plot is not None:
            render_plot(data, w, plot, title_extra=Path(mission.source).name)
        if quiet:
            return
        for warning in plan_warnings(planner, result, request):
            say(f"warning: {warning}")


@app.command()
def check(
    spec: Path = typer.Argument(..., help="Mission file, or - for standard input."),
    world: Path | None = typer.Argument(None, help="World file, or -; when given, the names the mission uses are checked too."),
    parens: bool = typer.Option(
        False, "--parens", help="Print the formula fully parenthesised: every operator's operands grouped."
    ),
    margin: float | None = _MARGIN,
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No warnings on stderr."),
) -> None:
    """Parse and validate; print the normalised formula."""
    from .spec import format_formula

    with _reported():
        mission, _ = _load(spec, world, quiet, foresee=True, margin=margin)
        typer.echo(format_formula(mission.formula, parens=parens))


def _valid_plan(plan_file: Path, mission: ast.Mission, world: World, one_robot: bool = False) -> dict:
    """The plan file's JSON object (with ``one_robot``, one with a list of waypoints), judged by the
    independent checker (VerificationError, exit 4, if invalid)."""
    from .check.verify import verify_plan

    try:
        data = json.loads(plan_file.read_text(encoding="utf-8"))
    except OSError as e:
        raise InputError(f"{plan_file}: cannot read the plan: {e.strerror}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise InputError(f"{plan_file}: not a JSON plan: {e}") from None
    if not isinstance(data, dict):
        raise InputError(f"{plan_file}: a plan is a JSON object, as written by 'itmp plan --format json'")
    if one_robot and not isinstance(data.get("waypoints"), list):
        raise InputError(f"{plan_file}: a one-robot plan as written by 'itmp plan --format json' is needed")
    violations = verify_plan(mission.formula, world, data)
    if violations:
        raise VerificationError(f"{plan_file}: the plan is invalid", [str(v) for v in violations])
    return data


@app.command()
def verify(
    spec: Path = typer.Argument(..., help="Mission file, or - for standard input."),
    world: Path = typer.Argument(..., help="World file, or - for standard input (not both)."),
    plan_file: Path = typer.Argument(
        ...,
        metavar="PLAN.json",
        help="A plan as written by 'itmp plan --format json', or a plain trace: only its waypoints (docs/output.md).",
    ),
    margin: float | None = _MARGIN,
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No warnings on stderr."),
) -> None:
    """Check a plan against its mission and world with the independent checker (exit 0 valid, 4 invalid), and
    print what its waypoints give: horizon, objective values, task instants."""
    from .check.verify import recomputed
    from .spec import format_number

    with _reported():
        mission, w = _load(spec, world, quiet, margin=margin)
        data = _valid_plan(plan_file, mission, w)
        derived = recomputed(mission.formula, w, data)
        tasks = ", ".join(f"{t['task']} @ {t['k']}" for t in derived["tasks"]) or "none"
        rows = [("horizon", str(derived["horizon"]))]
        unit = {"waypoints": " (GoTo steps)"}
        rows += [(kind, format_number(value) + unit.get(kind, "")) for kind, value in derived["objective"].items()]
        typer.echo(
            f"{plan_file}: valid\n" + "".join(f"{name:<10} {value}\n" for name, value in [*rows, ("tasks", tasks)]), nl=False
        )


@app.command()
def simulate(
    spec: Path = typer.Argument(..., help="Mission file, or - for standard input."),
    world: Path = typer.Argument(..., help="World file (with doors, a speed, a deadline), or -."),
    plan_file: Path = typer.Argument(..., metavar="PLAN.json", help="A plan written by 'itmp plan --format json'."),
    runs: int = typer.Option(100000, "-n", "--runs", min=1, help="How many sampled worlds to run the plan in."),
    seed: int = typer.Option(0, min=0, help="Seed of the samples: the same seed, the same estimate."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No warnings on stderr."),
) -> None:
    """Run a plan with its fallbacks in sampled worlds (door states, speed) and print the empirical success rate
    with a 95 % Wilson interval, beside the plan's analytic chance."""
    from .check.chance import as_planned, with_fallbacks
    from .check.simulate import simulate as run_simulation

    with _reported():
        mission, w = _load(spec, world, quiet)
        data = _valid_plan(plan_file, mission, w, one_robot=True)
        points = [(float(p["x"]), float(p["y"])) for p in data["waypoints"]]
        continuations = {}
        for c in (data.get("success") or {}).get("contingencies") or []:
            fallback = c.get("plan")
            continuations[c["door"]] = None if fallback == "none" else [(float(p["x"]), float(p["y"])) for p in fallback]
        done, planned = run_simulation(w, points, continuations, runs, seed)
        analytic = (with_fallbacks(w, points, continuations), as_planned(w, points)["probability"])
        lines = [f"runs            {runs} (seed {seed})"]
        for label, estimate, exact in (("with fallbacks", done, analytic[0]), ("as planned", planned, analytic[1])):
            lo, hi = estimate.interval()
            inside = "inside" if lo <= exact <= hi else "OUTSIDE"
            lines.append(f"{label:<16}{estimate.rate:.4f}  95% CI [{lo:.4f}, {hi:.4f}]  analytic {exact:.4f} ({inside})")
        typer.echo("\n".join(lines))


@app.command("import-map")
def import_map(
    map_file: Path = typer.Argument(..., metavar="MAP.yaml", help="A ROS map_server map: its YAML file (the image beside it)."),
    output: Path | None = typer.Option(None, "--output", "-o", help="Write the world to FILE (atomically) instead of stdout."),
    units: str = typer.Option("m", help="World units: m (the map's own) or mm (coordinates times 1000)."),
    unknown: str = typer.Option("occupied", help="What unknown cells are: occupied (never planned through) or free."),
    min_area: float = typer.Option(0.0, help="Drop occupied specks (4-connected) of smaller area, in world units²."),
    inflate: float = typer.Option(0.0, help="Grow every obstacle by this much on each side, in world units."),
    robot_start: str | None = typer.Option(None, metavar="X,Y", help="Write a robot starting here (with --robot-size)."),
    robot_size: float | None = typer.Option(None, help="The robot's footprint side, in world units (with --robot-start)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No summary on stderr."),
) -> None:
    """Turn a ROS occupancy-grid map into a world file: workspace, obstacles as rectangles, robot (docs/maps.md)."""
    from .maps import ImportOptions
    from .maps import import_map as make_world

    with _reported():
        start = None
        if robot_start is not None:
            try:
                sx, sy = (float(v) for v in robot_start.split(","))
            except ValueError:
                raise InputError(f"--robot-start needs X,Y, two numbers, got '{robot_start}'") from None
            start = (sx, sy)
        options = ImportOptions(units, unknown, min_area, inflate, start, robot_size)
        _check_writable(output, "-o")
        done = make_world(map_file, options)
        _emit(done.text, output)
        if not quiet:
            grid = done.grid
            say(
                f"itmp: {grid.columns} x {grid.rows} cells, {done.occupied_cells} occupied, {done.unknown_cells} unknown "
                f"(taken as {unknown}): {done.obstacles} obstacles"
            )


@app.command()
def solvers() -> None:
    """List the solvers usable on this machine, with their versions."""
    from .backends import available_solvers

    with _reported():
        rows = [("name", "version"), *available_solvers()]
        width = max(len(name) for name, _ in rows)
        typer.echo("\n".join(f"{name:<{width}}  {version}" for name, version in rows))


def _check_writable(path: Path | None, option: str) -> None:
    """A file an option will write must be creatable: its folder exists and may be written to."""
    if path is None:
        return
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise InputError(f"{option} {path}: is a folder, not a file")
    if not folder.is_dir():
        raise InputError(f"{option} {path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise InputError(f"{option} {path}: the folder {folder} is not writable")


def _emit(text: str, output: Path | None) -> None:
    if output is None:
        sys.stdout.write(text)
        sys.stdout.flush()
    else:
        try:
            write_atomic(output, text)
        except OSError as e:
            raise InputError(f"cannot write {output}: {e.strerror}") from None


@app.command()
def bench(
    family: list[str] | None = typer.Option(
        None,
        "--family",
        help="Scenario family (repeatable): seed, passages, maze, clutter, pickdrop, fleet (size RM: R robots, M tasks).",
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
        None, callback=_seconds, help="Seconds per run, at least 0.01 (default: the preset's)."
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
    from .batch.runner import ENGINES, Options
    from .bench import harness as benchmarks

    with _reported():
        if quick and full:
            raise InputError("choose one of --quick and --full")
        if engine not in ENGINES:
            raise InputError(f"--engine {engine}: choose one of {', '.join(ENGINES)}")
        if scheduler is not None and engine != "dask":
            raise InputError("--scheduler needs --engine dask")
        if force and runs is None:
            raise InputError("--force needs --runs DIR (without it no run is kept, so every run runs)")
        try:
            size_list = None if sizes is None else [int(s) for s in sizes.split(",") if s.strip()]
        except ValueError:
            raise InputError(f"--sizes needs comma-separated whole numbers, got '{sizes}'") from None
        report = (lambda _msg: None) if quiet else say
        config = benchmarks.configure(
            "full" if full else "quick", family, size_list, solver, formulation, time_limit, baseline, report, always_solve
        )
        if write_scenarios is not None:
            typer.echo("\n".join(str(p) for p in benchmarks.write_scenarios(config, write_scenarios)))
            return
        if output is not None:
            benchmarks.report_text([], config, output)  # a bad suffix fails now, not after the runs
        if plot_file is not None:
            benchmarks.require_matplotlib()
        options = Options(engine, jobs, scheduler, force, progress=not quiet)
        rows = benchmarks.run_bench(config, report, options, runs)
        sys.stdout.write(benchmarks.render_table(rows, config))
        sys.stdout.flush()
        if output is not None:
            _emit(benchmarks.report_text(rows, config, output), output)
        if plot_file is not None:
            benchmarks.plot(rows, plot_file)


@app.command()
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
        None, callback=_seconds, help="Seconds per mission, for the rows that set none (at least 0.01)."
    ),
    progress: bool = typer.Option(
        False, "--progress", help="Progress on stderr even when stderr is no terminal (then a line per mission, not a bar)."
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress and no summary line on stderr."),
) -> None:
    """Plan many missions on worker processes or a Dask cluster: one result file each, resumable."""
    from .batch.manifest import read_manifest
    from .batch.results import run_batch
    from .batch.runner import ENGINES, Options

    with _reported():
        if engine not in ENGINES:
            raise InputError(f"--engine {engine}: choose one of {', '.join(ENGINES)}")
        if scheduler is not None and engine != "dask":
            raise InputError("--scheduler needs --engine dask")
        defaults = {"objective": objective, "solver": solver, "time_limit": time_limit}
        tasks = read_manifest(manifest, {k: v for k, v in defaults.items() if v is not None})
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
        show = not quiet and (progress or sys.stderr.isatty())
        options = Options(engine, jobs or cores, scheduler, force, retry_failed, show)
        report = run_batch(tasks, output, options, (lambda _msg: None) if quiet else say)
        raise typer.Exit(report.exit_code)


def main() -> None:
    app()
