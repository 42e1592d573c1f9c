"""itmp bench through the shared runner (jobs/): the same report from one worker, two, or a Dask LocalCluster;
a bench interrupted mid-run leaves no process and resumes without running again what finished; a
changed input runs again."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from conftest import run_itmp

SMALL = (
    "--family",
    "passages",
    "--sizes",
    "1,2,3",
    "--solver",
    "cbc",
    "--solver",
    "highs",
    "--solver",
    "z3-direct",
    "--always-solve",
    "--time-limit",
    "20",
)
"""passages 1, 2 and 3, each with CBC, HiGHS and the hand-written Z3 model: nine runs."""
TIMINGS = ("build_ms", "solve_ms", "total_ms", "import_ms", "ratio")


def _report(path: Path) -> list[dict]:
    return json.loads(path.read_text(encoding="utf-8"))["runs"]


def _without_timings(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in row.items() if k not in TIMINGS} for row in rows]


def _stamps(folder: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in (folder / "runs").glob("*.json")}


def _workers(folder: Path) -> set[str]:
    return {json.loads(p.read_text(encoding="utf-8"))["worker"] for p in (folder / "runs").glob("*.json")}


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory) -> tuple[Path, Path]:
    """The reference: the default, one run at a time."""
    folder = tmp_path_factory.mktemp("one")
    done = run_itmp("bench", *SMALL, "--runs", folder / "runs", "-o", folder / "report.json", "-q")
    assert done.returncode == 0, done.stderr
    return folder / "report.json", folder / "runs"


@pytest.mark.parametrize("engine", ["local", "dask"])
def test_two_workers_give_the_report_of_one(one_worker, tmp_path, engine) -> None:
    reference, reference_runs = one_worker
    report, runs = tmp_path / "report.json", tmp_path / "runs"
    done = run_itmp("bench", *SMALL, "--runs", runs, "-o", report, "-j", "2", "--engine", engine, "-q")
    assert done.returncode == 0, done.stderr
    rows = _report(report)
    assert len(rows) == 9 and {r["status"] for r in rows} == {"optimal"}
    assert _without_timings(rows) == _without_timings(_report(reference))  # same runs, order, values, statuses
    assert all(r["total_ms"] > 0 for r in rows)
    assert len(_workers(runs)) == 2 and len(_workers(reference_runs)) == 1
    assert json.loads(report.read_text())["settings"] == json.loads(reference.read_text())["settings"]


def test_the_table_and_report_come_from_the_result_files(one_worker, tmp_path) -> None:
    """A second bench over a finished folder runs nothing and reports what the files hold."""
    reference, runs = one_worker
    before = _stamps(runs)
    again = run_itmp("bench", *SMALL, "--runs", runs, "-o", tmp_path / "again.json")
    assert again.returncode == 0, again.stderr
    assert "9 of 9 runs finished before" in again.stderr and "[1/" not in again.stderr
    assert _stamps(runs) == before
    assert _report(tmp_path / "again.json") == _report(reference)  # timings included: nothing ran
    assert again.stdout.count("passages") == 9


def test_a_changed_input_runs_again_and_force_reruns_everything(one_worker, tmp_path) -> None:
    import shutil

    runs = tmp_path / "runs"
    shutil.copytree(one_worker[1], runs)
    before = _stamps(runs)
    # The same runs under the same names, with another time limit: every key differs.
    changed = run_itmp("bench", *SMALL[:-1], "30", "--runs", runs, "-q")
    assert changed.returncode == 0, changed.stderr
    after = _stamps(runs)
    assert sorted(after) == sorted(before) and all(after[k] != before[k] for k in before)
    # Back to the first limit on a copy, with one result removed: only that run runs.
    shutil.rmtree(runs)
    shutil.copytree(one_worker[1], runs)
    (runs / "runs" / "passages-3.highs.tight.json").unlink()
    once = run_itmp("bench", *SMALL, "--runs", runs)
    assert "8 of 9 runs finished before" in once.stderr and "1 run now" in once.stderr
    assert [k for k in _stamps(runs) if _stamps(runs)[k] != before.get(k)] == ["passages-3.highs.tight.json"]
    forced = run_itmp("bench", *SMALL, "--runs", runs, "--force", "-q")
    assert forced.returncode == 0 and all(_stamps(runs)[k] != before[k] for k in before)


def _cmdline(process: psutil.Process) -> str:
    try:
        return " ".join(process.cmdline())
    except psutil.Error:  # gone, or a zombie, since the listing
        return ""


def _command(*args: object) -> list[str]:
    return [sys.executable, "-c", "from itmp_cli.cli import main; main()", *map(str, args)]


@pytest.mark.parametrize("stop, jobs", [(signal.SIGINT, 1), (signal.SIGTERM, 2)], ids=["sigint-j1", "sigterm-j2"])
def test_an_interrupted_bench_leaves_no_process_and_resumes(one_worker, tmp_path, stop, jobs) -> None:
    runs = tmp_path / "runs"
    bench = subprocess.Popen(
        _command("bench", *SMALL, "--runs", runs, "-j", jobs), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        # Stop it once a run has finished and another is being timed in its child process.
        deadline, timed = time.monotonic() + 90, []
        while time.monotonic() < deadline and not (timed and _stamps(runs)):
            family = psutil.Process(bench.pid).children(recursive=True)
            timed = [p for p in family if "itmp_cli.bench" in _cmdline(p)]
            time.sleep(0.01)
        assert timed and _stamps(runs), "no run finished in time"
        family = psutil.Process(bench.pid).children(recursive=True)
        bench.send_signal(stop)
        _, stderr = bench.communicate(timeout=60)
    finally:
        if bench.poll() is None:
            bench.kill()
    assert bench.returncode == (130 if stop == signal.SIGINT else 143), stderr
    assert "run again to resume" in stderr and "Traceback" not in stderr
    deadline = time.monotonic() + 5  # multiprocessing's resource tracker ends itself once the bench is gone
    alive = lambda: [p.pid for p in family if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    while alive() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert alive() == []  # the workers and the timed children (with any solver they started)
    kept = _stamps(runs)
    assert 1 <= len(kept) < 9, "the interrupt came too late to test anything"
    resumed = run_itmp("bench", *SMALL, "--runs", runs, "-o", tmp_path / "report.json")
    assert resumed.returncode == 0, resumed.stderr
    assert f"{len(kept)} of 9 runs finished before" in resumed.stderr and f"{9 - len(kept)} run now" in resumed.stderr
    assert all(_stamps(runs)[k] == kept[k] for k in kept)
    assert _without_timings(_report(tmp_path / "report.json")) == _without_timings(_report(one_worker[0]))


def test_without_runs_nothing_is_kept_and_force_is_refused(tmp_path) -> None:
    done = run_itmp("bench", "--family", "seed", "--solver", "highs", "--baseline", "highs", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert list(tmp_path.iterdir()) == [] and "kept in" not in done.stderr
    refused = run_itmp("bench", "--family", "seed", "--force", cwd=tmp_path)
    assert refused.returncode == 2 and "--force needs --runs" in refused.stderr
    for args, why in [
        (("--engine", "spark"), "choose one of local, dask"),
        (("--scheduler", "tcp://x:1"), "needs --engine dask"),
    ]:
        bad = run_itmp("bench", "--family", "seed", *args, cwd=tmp_path)
        assert bad.returncode == 2 and why in bad.stderr
