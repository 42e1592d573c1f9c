"""The bench's output: the report's columns and ratios, the table on stdout, the CSV or JSON report
file (docs/benchmarks.md describes each column), and the plot."""

from __future__ import annotations

import csv
import importlib.util
import io
import json
import math
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..spec.format import format_number
from .config import MAX_HORIZON, Config
from .isolate import timeout_for

COLUMNS = (
    "family",
    "size",
    "instance",
    "solver",
    "formulation",
    "status",
    "objective",
    "bound",
    "matches_bound",
    "optimality",
    "horizon",
    "solver_used",
    "solver_ran",
    "binaries",
    "constraints",
    "build_ms",
    "solve_ms",
    "total_ms",
    "import_ms",
    "ratio",
    "message",
)
"""The report's columns, in order (docs/benchmarks.md describes each)."""
SETTLED = ("optimal", "no-plan")
"""Statuses of runs that ended with a proven answer; the others hit a limit or failed."""


def add_ratios(rows: list[dict[str, Any]], baseline: str) -> None:
    """Each run's total time over the baseline solver's on the same instance and formulation."""
    reference = {(r["instance"], r["formulation"]): r["total_ms"] for r in rows if r["solver"] == baseline}
    for row in rows:
        base = reference.get((row["instance"], row["formulation"]))
        row["ratio"] = round(row["total_ms"] / base, 3) if row["total_ms"] is not None and base else None


def render_table(rows: list[dict[str, Any]], config: Config) -> str:
    from rich.table import Table

    from ..render.console import plain_text

    title = f"itmp bench: time limit {config.time_limit:g} s, ratio against {config.baseline}"
    title += ", solver called in every run" if config.always_solve else ""
    table = Table(title=title, title_justify="left")
    headings = (
        "family",
        "size",
        "solver",
        "formulation",
        "status",
        "objective",
        "binaries",
        "constraints",
        "build ms",
        "solve ms",
        "total ms",
        "ratio",
    )
    for heading in headings:
        table.add_column(heading, justify="left" if heading in ("family", "solver", "formulation", "status") else "right")
    for r in rows:
        table.add_row(
            r["family"],
            str(r["size"]),
            r["solver"] + (f" → {r['solver_ran']}" if r["solver"] == "auto" and r.get("solver_ran") else ""),
            r["formulation"],
            r["status"],
            _number(r["objective"]),
            _number(r["binaries"]),
            _number(r["constraints"]),
            _ms(r["build_ms"]),
            _ms(r["solve_ms"]),
            _ms(r["total_ms"]),
            "" if r["ratio"] is None else f"{r['ratio']:.2f}",
        )
    return plain_text(table)


def report_text(rows: list[dict[str, Any]], config: Config, path: Path) -> str:
    """The report file's text: CSV or JSON, chosen by the suffix."""
    suffix = path.suffix.lower()
    if suffix == ".json":
        settings = {
            "time_limit_s": config.time_limit,
            "baseline": config.baseline,
            "max_horizon": MAX_HORIZON,
            "always_solve": config.always_solve,
            "timeout_s": timeout_for(config.time_limit),
        }
        return json.dumps({"settings": settings, "runs": rows}, indent=2) + "\n"
    if suffix == ".csv":
        out = io.StringIO()
        writer = csv.DictWriter(out, fieldnames=COLUMNS, lineterminator="\n", extrasaction="ignore")
        writer.writeheader()
        writer.writerows({k: "" if v is None else v for k, v in r.items()} for r in rows)
        return out.getvalue()
    raise InputError(f"-o needs a .csv or .json file name, got '{path}'")


def require_matplotlib() -> None:
    """Fail before an hour of runs, not after, when --plot cannot be honoured."""
    if importlib.util.find_spec("matplotlib") is None:
        raise InputError(
            "--plot needs matplotlib: pip install matplotlib, or install itmp with its plot extra ('.[plot]' from a checkout)"
        )


def plot(rows: list[dict[str, Any]], path: Path) -> None:
    """Total time against size, one line per solver (and formulation), one subplot per family, log y."""
    from ..io_util import write_atomic_with

    require_matplotlib()
    from matplotlib.figure import Figure

    families = list(dict.fromkeys(r["family"] for r in rows))
    several_formulations = len({r["formulation"] for r in rows}) > 1
    columns = min(len(families), 3)
    lines = math.ceil(len(families) / columns)
    figure = Figure(figsize=(4.5 * columns, 3.6 * lines))  # no pyplot: no global backend, nothing to close
    axes = figure.subplots(lines, columns, squeeze=False)
    for ax, family in zip(axes.flat, families):
        mine = [r for r in rows if r["family"] == family and r["total_ms"]]
        for key in dict.fromkeys((r["solver"], r["formulation"]) for r in mine):
            series = sorted(
                (r["size"], r["total_ms"], r["status"] in SETTLED) for r in mine if (r["solver"], r["formulation"]) == key
            )
            label = f"{key[0]} ({key[1]})" if several_formulations else key[0]
            (line,) = ax.plot([s for s, _, _ in series], [t for _, t, _ in series], marker="o", label=label)
            unfinished = [(s, t) for s, t, ok in series if not ok]
            if unfinished:
                ax.plot(*zip(*unfinished), linestyle="none", marker="x", markersize=10, color=line.get_color())
        ax.set_yscale("log")
        ax.set_xticks(sorted({r["size"] for r in mine}))
        ax.set_title(family)
        ax.set_xlabel("size")
        ax.set_ylabel("total ms")
        ax.legend(fontsize="small")
    for ax in list(axes.flat)[len(families) :]:
        ax.set_visible(False)
    figure.suptitle("itmp bench: total time per run (× = not proven: limit, timeout or failure)")
    figure.tight_layout()
    write_atomic_with(path, lambda tmp: figure.savefig(tmp, format="png", dpi=100))


def _ms(value: float | None) -> str:
    return "" if value is None else f"{value:.0f}"


def _number(value: float | None) -> str:
    return "" if value is None else format_number(round(value, 3))
