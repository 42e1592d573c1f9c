"""The local engine: ``jobs`` worker processes on this machine, each fed one job at a time.

A small pool of its own rather than ``concurrent.futures.ProcessPoolExecutor``: on Python 3.11 that
pool can neither say which job a dead worker held (a death breaks the whole pool) nor end its
workers at once on Ctrl-C. Here each worker has its own pipe, so a death costs exactly the job it
held, which goes back to the queue (up to MAX_ATTEMPTS runs), and a replacement starts.

Workers are started by ``spawn`` (no copy of the parent's threads or locks) with SIGINT ignored, so a
Ctrl-C at the terminal reaches the parent only: it ends the workers itself, and a solver child of a
worker (CBC, a benchmark's timed child) is ended through the worker's SIGTERM handling instead.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
from collections import Counter, deque
from collections.abc import Callable
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess
from typing import Any

from ..errors import SolverError, Terminated
from .job import Job

MAX_ATTEMPTS = 3
"""Runs of one job whose worker died, before it is recorded as failed (it may be what kills them)."""
STOP_GRACE_S = 5.0


READY = "ready"
"""A worker's first message, once its imports are done: only then is it given jobs, so a worker
that cannot start (a broken install, a main module spawn cannot re-import) is a clear error and not
every job's failure."""


def _serve(conn: Connection, warm_up: Callable[[], None] | None) -> None:
    """A worker's life: import once, then run what the pipe brings until it brings None or closes. A
    job that turns SIGTERM into Terminated (to end its child) ends the worker quietly with it."""
    if warm_up is not None:
        warm_up()
    conn.send(READY)
    with contextlib.suppress(Terminated):
        while True:
            try:
                job = conn.recv()
            except (EOFError, OSError):  # the parent is gone
                return
            if job is None:
                return
            conn.send(job.run())


class _Worker:
    def __init__(self, context: multiprocessing.context.BaseContext, warm_up: Callable[[], None] | None):
        self.conn, child_end = context.Pipe()
        self.process: BaseProcess = context.Process(target=_serve, args=(child_end, warm_up), daemon=True)
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # inherited: the child starts ignoring it
        try:
            self.process.start()
        finally:
            signal.signal(signal.SIGINT, previous)
        child_end.close()
        self.ready = False
        self.job: Job | None = None

    def give(self, job: Job) -> None:
        """Hand the worker a job. One that died since its last answer cannot take it (a broken pipe): the
        job stays its own, and the death, seen by its sentinel, puts the job back in the queue."""
        self.job = job
        with contextlib.suppress(OSError):
            self.conn.send(job)

    def stop(self, gently: bool) -> None:
        """Ask an idle worker to leave; end a busy one (or one that does not leave) with SIGTERM, then SIGKILL."""
        if gently and self.process.is_alive():
            try:
                self.conn.send(None)
            except OSError:
                pass
            self.process.join(STOP_GRACE_S)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join(STOP_GRACE_S)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()
        self.conn.close()


def run(todo: list[Any], jobs: int, deliver: Callable[[Any, Any], None], warm_up: Callable[[], None] | None) -> None:
    """Run every job of ``todo`` on ``jobs`` processes, calling ``deliver`` in this thread as each one
    finishes; ``warm_up`` (a module-level function: it is pickled), if any, runs in each worker first.

    On any exception (KeyboardInterrupt included) the workers are ended before it goes on: none is
    left behind, and a job in flight is simply not delivered (a resumed run does it).
    """
    context = multiprocessing.get_context("spawn")
    queue, attempts, failed_starts = deque(todo), Counter[str](), 0
    workers = [_Worker(context, warm_up) for _ in range(min(jobs, len(todo)))]
    finished = False
    try:
        while queue or any(w.job is not None for w in workers):
            for worker in workers:
                if worker.ready and worker.job is None and queue:
                    worker.give(queue.popleft())
            listening = {w.conn: w for w in workers if w.job is not None or not w.ready}
            ready = wait([*listening, *(w.process.sentinel for w in workers)])
            dead = {w for w in workers if w.process.sentinel in ready}
            for conn in (c for c in ready if c in listening):
                worker = listening[conn]
                try:
                    message = conn.recv()
                except (EOFError, OSError):
                    dead.add(worker)
                    continue
                if message == READY:
                    worker.ready = True
                    continue
                job, worker.job = worker.job, None
                deliver(job, message)
            for worker in dead:
                worker.process.join()
                code = worker.process.exitcode
                if not worker.ready:
                    failed_starts += 1
                    if failed_starts > len(workers):
                        raise SolverError(f"the worker processes exit before they are ready (exit status {code})")
                job, worker.job = worker.job, None
                if job is not None:
                    attempts[job.name] += 1
                    if attempts[job.name] < MAX_ATTEMPTS:
                        queue.appendleft(job)
                    else:
                        why = f"the worker process died {MAX_ATTEMPTS} times {job.doing} (last exit status {code})"
                        deliver(job, job.lost(why))
                worker.conn.close()
                workers[workers.index(worker)] = _Worker(context, warm_up)
        finished = True
    finally:
        for worker in workers:
            worker.stop(gently=finished)
