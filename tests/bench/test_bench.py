"""itmp bench through the real command line: the table, the CSV and JSON reports, the plot, written scenarios."""

from __future__ import annotations

import csv
import importlib.util
import json

import pytest
from conftest import run_itmp

from itmp_cli.bench import isolate
from itmp_cli.bench.config import REFERENCE, configure
from itmp_cli.bench.measure import run_one
from itmp_cli.bench.report import COLUMNS, add_ratios
from itmp_cli.errors import InputError

TINY = (
    "--family",
    "seed",
    "--family",
    "passages",
    "--sizes",
    "1",
    "--solver",
    "cbc",
    "--solver",
    "highs",
    "--time-limit",
    "20",
    "--always-solve",
)


@pytest.fixture(scope="module")
def csv_run(tmp_path_factory):
    """One tiny bench, shared: it is the slow part of this file."""
    folder = tmp_path_factory.mktemp("bench")
    plot = folder / "times.png" if importlib.util.find_spec("matplotlib") else None
    extra = ("--plot", str(plot)) if plot else ()
    done = run_itmp("bench", *TINY, "-o", str(folder / "report.csv"), *extra)
    return done, folder / "report.csv", plot


def test_table_lists_every_run(csv_run) -> None:
    done, _, _ = csv_run
    assert done.returncode == 0, done.stderr
    lines = [line for line in done.stdout.splitlines() if "│" in line]
    for family in ("seed", "passages"):
        assert {solver for solver in ("cbc", "highs") if any(family in row and f" {solver} " in row for row in lines)} == {
            "cbc",
            "highs",
        }
    assert "[1/4]" in done.stderr and "[1/4]" not in done.stdout  # progress on stderr only


def test_csv_has_one_row_per_run_with_the_documented_columns(csv_run) -> None:
    _, report, _ = csv_run
    with report.open(newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    assert tuple(reader.fieldnames) == COLUMNS
    assert sorted((r["instance"], r["solver"]) for r in rows) == [
        ("passages-1", "cbc"),
        ("passages-1", "highs"),
        ("seed", "cbc"),
        ("seed", "highs"),
    ]
    for row in rows:
        assert row["status"] == "optimal" and row["matches_bound"] == "True"
        assert int(row["binaries"]) > 0 and int(row["constraints"]) > 0
        assert float(row["total_ms"]) >= float(row["solve_ms"]) > 0 and row["solver_used"] == "True"
        assert float(row["import_ms"]) >= 0  # measured apart: the solver library loads before the clock starts
        if row["solver"] == "cbc":
            assert float(row["ratio"]) == 1.0
    assert {r["objective"] for r in rows if r["instance"] == "seed"} == {"42500.0"}


def test_without_always_solve_the_geometry_settles_the_seed() -> None:
    row = run_one("seed", 1, "cbc", "tight", 20.0)
    assert row["status"] == "optimal" and row["matches_bound"] and row["solver_used"] is False
    assert row["solve_ms"] == 0.0 and row["objective"] == 42500.0


def test_plot_is_a_png(csv_run) -> None:
    _, _, plot = csv_run
    if plot is None:
        pytest.skip("matplotlib is not installed")
    assert plot.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")


def test_json_report_parses(tmp_path) -> None:
    report = tmp_path / "report.json"
    done = run_itmp("bench", "--family", "seed", "--solver", "highs", "--baseline", "highs", "-o", str(report), "-q")
    assert done.returncode == 0, done.stderr
    data = json.loads(report.read_text(encoding="utf-8"))
    assert data["settings"]["baseline"] == "highs"
    [run] = data["runs"]
    assert set(run) >= set(COLUMNS) and run["status"] == "optimal" and run["ratio"] == 1.0


def test_written_scenarios_pass_itmp_check(tmp_path) -> None:
    done = run_itmp("bench", "--quick", "--write-scenarios", str(tmp_path / "scenarios"))
    assert done.returncode == 0, done.stderr
    paths = done.stdout.split()
    specs, worlds = paths[0::2], paths[1::2]
    assert len(specs) == 10 and all(p.endswith(".ltl") for p in specs) and all(p.endswith(".yaml") for p in worlds)
    for spec, world in zip(specs, worlds):
        checked = run_itmp("check", spec, world)
        assert checked.returncode == 0, checked.stderr


@pytest.mark.parametrize(
    "args",
    [
        ("--quick", "--full"),
        ("--family", "mazes"),
        ("--family", "maze", "--sizes", "1"),
        ("--sizes", "two"),
        ("--solver", "nosuchsolver"),
        ("--solver", "highs", "--baseline", "cbc"),  # the baseline is not run
        ("--formulation", "loose"),
        ("--family", "seed", "-o", "report.txt"),
    ],
)
def test_bad_choices_are_usage_errors(tmp_path, args) -> None:
    done = run_itmp("bench", *args, cwd=tmp_path)
    assert done.returncode == 2, (done.stdout, done.stderr)
    assert done.stdout == "" and "error" in done.stderr


def test_ratio_is_against_the_baseline_on_the_same_instance_and_formulation() -> None:
    rows = [
        {"instance": "a", "formulation": "tight", "solver": "cbc", "total_ms": 200.0},
        {"instance": "a", "formulation": "tight", "solver": "highs", "total_ms": 50.0},
        {"instance": "a", "formulation": "slides", "solver": "cbc", "total_ms": 100.0},
        {"instance": "a", "formulation": "slides", "solver": "highs", "total_ms": 300.0},
        {"instance": "b", "formulation": "tight", "solver": "highs", "total_ms": 10.0},
    ]
    add_ratios(rows, "cbc")
    assert [r["ratio"] for r in rows] == [1.0, 0.25, 1.0, 3.0, None]


def test_a_run_that_overruns_its_wall_clock_is_a_timeout(monkeypatch) -> None:
    monkeypatch.setattr(isolate, "TIMEOUT_SLACK_S", 0.0)
    row = isolate.run_isolated("seed", 1, "cbc", "tight", 0.01)  # killed long before the interpreter is up
    assert row["status"] == "timeout" and row["total_ms"] > 0


def test_a_child_that_dies_is_a_crash_not_a_harness_failure() -> None:
    row = isolate.run_isolated("no-such-family", 1, "cbc", "tight", 5.0)
    assert row["status"] == "crash" and "no-such-family" in row["message"]


@pytest.mark.parametrize("family, size", [("passages", 2), ("maze", 3), ("clutter", 10)])
def test_straightforward_z3_model_finds_the_planners_optimum(family: str, size: int) -> None:
    """The hand-written Z3 model is a second, independent model of a go-to instance: same optimum."""
    direct = run_one(family, size, REFERENCE, "tight", 60.0)
    planned = run_one(family, size, "cbc", "tight", 60.0)
    assert direct["status"] == planned["status"] == "optimal"
    assert direct["horizon"] == planned["horizon"]
    assert direct["objective"] == pytest.approx(planned["objective"], abs=1e-6)
    assert direct["total_ms"] == pytest.approx(direct["build_ms"] + direct["solve_ms"], abs=0.2)


def test_straightforward_z3_model_refuses_other_missions() -> None:
    row = run_one("pickdrop", 1, REFERENCE, "tight", 20.0)
    assert row["status"] == "error" and "F GoTo(goal)" in row["message"]


def test_auto_can_be_the_baseline() -> None:
    """`--baseline auto` compares against the default rule (it was an internal error)."""
    config = configure("quick", ["seed"], None, ["auto", "cpsat"], None, None, "auto", lambda _msg: None)
    assert config.baseline == "auto"
    with pytest.raises(InputError, match="must be one of the solvers run"):
        configure("quick", ["seed"], None, ["cpsat"], None, None, "auto", lambda _msg: None)


def test_the_default_baseline_follows_the_solvers_run() -> None:
    """Found by a new-user trial: `--solver cpsat --solver highs` failed for want of cbc, the default."""
    assert configure("quick", ["seed"], None, ["cpsat", "highs"], None, None, None, lambda _msg: None).baseline == "cpsat"
    assert configure("quick", ["seed"], None, ["highs", "cbc"], None, None, None, lambda _msg: None).baseline == "cbc"
