"""The commands of ``itmp``. Thin: options in, one library call, text out, errors to exit codes.

stdout carries only the result; warnings, progress and errors go to stderr. Each command imports what
it needs when it runs: ``itmp --version`` and ``itmp check`` should not pay for the solvers, the
geometry or the planner.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from .. import __version__
from ..errors import InputError
from ..io_util import write_atomic_with
from ..render import render
from .mission import load, read_inputs, valid_plan
from .runs import batch, bench
from .terminal import (
    check_writable,
    emit,
    format_name,
    reported,
    say,
    seconds,
    shows_progress,
    solver_option,
    stopping,
    warner,
)

if TYPE_CHECKING:
    from ..backends import Backend
    from ..world import World

app = typer.Typer(
    add_completion=False,
    rich_markup_mode=None,  # help texts hold literal brackets such as [default: ...]
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Optimized integrated task and motion planning: CLTLB(D) missions to optimal waypoint plans.",
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"itmp {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version and exit."),
) -> None:
    """itmp plans robot missions written in CLTLB(D)."""


_MARGIN = typer.Option(
    None,
    min=0,
    help="Room kept beyond the robot's footprint from obstacles and walls, in world units (sets robot.margin; "
    "give verify the margin the plan was made with).",
)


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
        callback=solver_option,
        help="Solver: auto (no solver when exact geometry settles the mission, else CP-SAT for exact integer models "
        "Z3 where every coefficient is a short decimal, HiGHS for the rest), cpsat, highs, z3, cbc, or another one "
        "'itmp solvers' lists.",
    ),
    time_limit: float | None = typer.Option(
        None,
        callback=seconds,
        help="Seconds for the whole search (at least 0.01); then, as on the first Ctrl-C or SIGTERM, the best checked plan.",
    ),
    always_solve: bool = typer.Option(
        False, "--always-solve", help="Call the solver even when the exact-geometry plan already meets the lower bound."
    ),
    format: str = typer.Option(
        "table",
        "--format",
        "-f",
        callback=format_name,
        help="Output format: table, json, csv, nav2 (ROS 2 poses, YAML) or geojson (plan and world).",
    ),
    frame: str | None = typer.Option(None, help="nav2: the poses' header.frame_id [default: map]."),
    units: str | None = typer.Option(
        None, help="nav2: the world's units, m or mm; poses are in metres [default: what import-map wrote, else m]."
    ),
    robot: str | None = typer.Option(
        None, help="nav2, several robots: the robot whose poses to write [default: with -o DIR, a file per robot]."
    ),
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
    """Plan a mission: parse, encode, solve, check, print the waypoints. The first Ctrl-C or SIGTERM ends
    the search with the best checked plan so far, as the time limit does; a second one aborts."""
    from ..planning.clock import Stop
    from ..planning.planner import Request  # the planner loads here, before the clock starts
    from ..planning.run import plan_mission
    from ..render.plot import check_plot_path, render_plot

    with reported():
        _check_nav2_options(format, frame, units, robot)
        writer = None if export_model is None else _model_writer(solver, export_model)
        if plot is not None:
            check_plot_path(plot)
        check_writable(export_model, "--export-model")  # before the solve, not after it
        if not (format == "nav2" and output is not None and output.is_dir()):  # a fleet's folder: checked below
            check_writable(output, "-o")
        started = time.monotonic()  # --time-limit counts from here: loading the files is part of the run
        mission, w, declared = read_inputs(spec, world, margin)
        targets = _outputs(format, w, robot, output)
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
        warn = warner(quiet)
        report = (lambda msg: say(f"itmp: {msg}")) if shows_progress(quiet, progress) else None
        stop = Stop()
        with stopping(stop, quiet):
            planned = plan_mission(mission, w, request, warn, report, started, stop)
            if writer is not None and planned.planner.chosen is not None:
                model = planned.planner.export_model()
                try:
                    write_atomic_with(export_model, lambda tmp: writer.export(model, tmp))
                except OSError as e:
                    raise InputError(f"cannot write {export_model}: {e.strerror}") from None
            data = planned.plan.to_json(timing=not no_timing)
            units = units or declared
            if format == "nav2" and units is None and not quiet:
                say("warning: nav2 poses are in metres and --units was not given: the world's units are taken as metres")
            for name, target in targets:
                if name is not None and target is not None:  # a fleet's folder of nav2 files
                    target.parent.mkdir(exist_ok=True)
                emit(render(format, data, w, frame or "map", units or "m", name), target)
            if plot is not None:
                render_plot(data, w, plot, title_extra=Path(mission.source).name)
        for warning in planned.warnings:
            warn(warning)


def _outputs(format: str, world: World, robot: str | None, output: Path | None) -> list[tuple[str | None, Path | None]]:
    """Where the result goes: (the robot whose nav2 poses, the file; None for stdout). A plan of several
    robots goes to nav2 one robot at a time: ``--robot ID``, or with ``-o DIR`` a file ``DIR/ID.yaml`` each."""
    names = [r.name for r in world.robots]
    if robot is not None and robot not in names:
        raise InputError(f"--robot {robot}: the world has no such robot (its robots: {', '.join(names)})")
    if format != "nav2" or len(names) == 1 or robot is not None:
        if output is not None and output.is_dir():
            check_writable(output, "-o")  # says it is a folder
        return [(None if len(names) == 1 else robot, output)]
    if output is None or (output.exists() and not output.is_dir()):
        raise InputError(
            f"--format nav2 writes one robot's plan at a time: give --robot ID, or -o DIR for a file per robot "
            f"(robots: {', '.join(names)})"
        )
    check_writable(output if not output.is_dir() else output / f"{names[0]}.yaml", "-o")  # the folder is made with the plan
    return [(name, output / f"{name}.yaml") for name in names]


def _check_nav2_options(format: str, frame: str | None, units: str | None, robot: str | None) -> None:
    """``--frame``, ``--units`` and ``--robot`` belong to ``--format nav2``."""
    if format != "nav2" and (frame is not None or units is not None or robot is not None):
        raise InputError("--frame, --units and --robot are options of --format nav2")
    if units not in (None, "m", "mm"):
        raise InputError(f"--units is m or mm, got '{units}'")
    if frame is not None and not frame.strip():
        raise InputError("--frame needs a frame name, e.g. map")


def _model_writer(solver: str, export_model: Path) -> Backend:
    """The back end that writes ``--export-model`` (backends.exporter), its complaint naming the file."""
    from ..backends import exporter

    try:
        return exporter(solver, export_model.suffix)
    except InputError as e:
        raise InputError(f"{e}, got '{export_model}'") from None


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
    from ..spec import format_formula

    with reported():
        mission, _ = load(spec, world, quiet, foresee=True, margin=margin)
        typer.echo(format_formula(mission.formula, parens=parens))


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
    from ..check.verify import recomputed
    from ..render.table import tasks_text
    from ..spec import format_number

    with reported():
        mission, w = load(spec, world, quiet, margin=margin)
        data = valid_plan(plan_file, mission, w)
        derived = recomputed(mission.formula, w, data)
        tasks = tasks_text(derived["tasks"])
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
    from ..check.chance import as_planned, with_fallbacks
    from ..check.simulate import simulate as run_simulation

    with reported():
        mission, w = load(spec, world, quiet)
        data = valid_plan(plan_file, mission, w, one_robot=True)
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
    from ..maps import ImportOptions
    from ..maps import import_map as make_world

    with reported():
        start = None
        if robot_start is not None:
            try:
                sx, sy = (float(v) for v in robot_start.split(","))
            except ValueError:
                raise InputError(f"--robot-start needs X,Y, two numbers, got '{robot_start}'") from None
            start = (sx, sy)
        options = ImportOptions(units, unknown, min_area, inflate, start, robot_size)
        check_writable(output, "-o")
        done = make_world(map_file, options)
        emit(done.text, output)
        if not quiet:
            grid = done.grid
            say(
                f"itmp: {grid.columns} x {grid.rows} cells, {done.occupied_cells} occupied, {done.unknown_cells} unknown "
                f"(taken as {unknown}): {done.obstacles} obstacles"
            )


@app.command()
def solvers() -> None:
    """List the solvers usable on this machine, with their versions."""
    from ..backends import available_solvers

    with reported():
        rows = [("name", "version"), *available_solvers()]
        width = max(len(name) for name, _ in rows)
        typer.echo("\n".join(f"{name:<{width}}  {version}" for name, version in rows))


app.command()(bench)
app.command()(batch)


def main() -> None:
    app()
