"""The Dask engine: the same jobs on a dask.distributed cluster, outcomes written by this client.

With ``--scheduler ADDRESS`` the jobs go to an existing cluster; without it, to a LocalCluster of
``jobs`` worker processes with one thread each, on loopback. A worker that dies takes its job back
to the scheduler, which runs it elsewhere (up to ``distributed.scheduler.allowed-failures`` + 1
times, then KilledWorker: that job is recorded as failed).

The time limit on Dask: jobs run in a worker's thread, not its main thread, and signals reach only
the main thread, so the timer that cuts the exact-geometry pre-pass short (planning/clock.py) is not
armed there; that pre-pass runs to its end, while every solve and the horizon search still keep to
the limit. On the local engine jobs run in the main thread and the whole limit holds.
"""

from __future__ import annotations

import contextlib
import logging
import signal
import uuid
from collections.abc import Callable
from typing import Any

from ..errors import InputError, SolverError

CONNECT_TIMEOUT_S = 30


def _run(job: Any) -> Any:
    """What a Dask worker calls: the job's own ``run``."""
    return job.run()


def run(todo: list[Any], jobs: int, scheduler: str | None, deliver: Callable[[Any, Any], None]) -> None:
    """Run every job of ``todo`` on the cluster, calling ``deliver`` in this thread as each one finishes;
    on any exception the jobs are cancelled and a cluster started here is shut down with its workers."""
    try:
        from distributed import Client, LocalCluster, as_completed
        from distributed.scheduler import KilledWorker
    except ImportError:
        raise InputError(
            "--engine dask needs dask.distributed: pip install 'dask[distributed]' (the batch extra of itmp)"
        ) from None
    with contextlib.ExitStack() as stack:
        if scheduler is None:
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # the workers inherit it: Ctrl-C is ours to handle
            try:
                cluster = LocalCluster(
                    n_workers=jobs,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address="127.0.0.1:0",  # None still opens one on every interface
                    silence_logs=logging.CRITICAL,  # the runner reports what matters; a cancelled gather is no news
                )
            finally:
                signal.signal(signal.SIGINT, previous)
            stack.enter_context(cluster)
            client = stack.enter_context(Client(cluster))
        else:
            try:
                client = stack.enter_context(Client(scheduler, timeout=CONNECT_TIMEOUT_S))
            except (OSError, TimeoutError, ValueError) as e:
                raise InputError(f"--scheduler {scheduler}: cannot reach a Dask scheduler there: {e}") from None
        run_id = uuid.uuid4().hex[:8]
        futures = {client.submit(_run, j, key=f"itmp-{j.name}-{run_id}", pure=False): j for j in todo}
        try:
            for future in as_completed(futures):
                job = futures[future]
                try:
                    outcome = future.result()
                except KilledWorker:
                    outcome = job.lost(f"the Dask workers running this {job.noun} died each time (KilledWorker)")
                except Exception as e:  # the cluster, not the job: record nothing, so a rerun resumes
                    raise SolverError(f"Dask could not run {job.noun} {job.name}: {type(e).__name__}: {e}") from None
                deliver(job, outcome)
                future.release()
        finally:
            client.cancel(list(futures))
