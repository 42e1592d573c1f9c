"""The back-end interface (lower, run, read back) and what every back end returns: an explicit status
that tells a proven optimum from a mere plan. A solve runs on a thread of its own, watched: the
caller sees the best plan's objective and the bound as they improve, and may stop it at any time."""

from __future__ import annotations

import contextlib
import enum
import math
import signal
import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Generic, TypeVar

from ..errors import Terminated
from ..model.core import Model, Var

Lowered = TypeVar("Lowered")
"""What ``lower`` makes of a model for one back end."""
Answer = TypeVar("Answer")
"""What ``run`` gets from the solver, for ``read_back``."""


class Status(enum.Enum):
    OPTIMAL = "optimal"
    """A plan, proven optimal for the model."""
    FEASIBLE = "feasible"
    """A plan whose optimality was not proven (a limit was reached, or none was asked for)."""
    INFEASIBLE = "infeasible"
    """Proven: no plan exists for the model."""
    CUTOFF = "cutoff"
    """Proven: no plan better than the cutoff the caller asked to beat (a better plan, not any plan)."""
    UNKNOWN = "unknown"
    """A limit was reached before any plan was found, or the solver could not decide."""
    ERROR = "error"

    @property
    def has_plan(self) -> bool:
        return self in (Status.OPTIMAL, Status.FEASIBLE)


@dataclass
class Result:
    status: Status
    values: dict[Var, float] = field(default_factory=dict)
    objective: float | None = None
    solve_ms: float = 0.0
    message: str = ""


PROGRESS_EVERY = 2.0
"""Seconds between two reports of a running solve."""
ABORT_WAIT = 5.0
"""Seconds an aborted solve is given to stop before its caller goes on without it."""


class Watch:
    """A running solve as its caller sees it. The back end reports the objective of its best plan and
    its bound as they improve (``improved``, from the solver's callbacks or from ``poll``) and says how
    its solver is stopped (``interrupt_with``); the caller, or a signal handler, calls ``stop``: the
    solver then ends as at a time limit, with the best plan it has. Thread-safe."""

    def __init__(self, incumbent: float | None = None):
        self.incumbent = incumbent
        self.bound: float | None = None
        self.stopped = False
        self.poll: Callable[[], None] | None = None
        """What reads a solver that has no callbacks (CBC's log), before each report."""
        self._interrupt: Callable[[], None] | None = None
        self._kill: Callable[[], None] | None = None
        self._lock = threading.RLock()  # a signal handler may call stop while this thread holds it

    def improved(self, incumbent: float | None = None, bound: float | None = None) -> None:
        """A better plan's objective, a better bound (a solver's infinities, for none yet, are left out)."""
        incumbent = incumbent if incumbent is not None and math.isfinite(incumbent) else None
        bound = bound if bound is not None and math.isfinite(bound) else None
        with self._lock:
            if incumbent is not None and (self.incumbent is None or incumbent < self.incumbent):
                self.incumbent = incumbent
            if bound is not None and (self.bound is None or bound > self.bound):
                self.bound = bound

    def interrupt_with(self, interrupt: Callable[[], None], kill: Callable[[], None] | None = None) -> None:
        """How the solver is stopped (``kill``: at once, without its answer); called now if a stop came first."""
        with self._lock:
            self._interrupt, self._kill = interrupt, kill
            stopped = self.stopped
        if stopped:
            interrupt()

    def stop(self) -> None:
        """End the solve as a time limit would: the solver returns the best plan it has."""
        with self._lock:
            self.stopped = True
            interrupt = self._interrupt
        if interrupt is not None:
            interrupt()

    def abort(self) -> None:
        """End the solve at once; its answer is not wanted. May be called again, for what started since."""
        with self._lock:
            self.stopped = True
            end = self._kill or self._interrupt
        if end is not None:
            end()


def watched(work: Callable[[], Answer], watch: Watch, tick: Callable[[Watch], None] | None) -> Answer:
    """``work()`` (a solver's run) on a thread of its own while this thread waits, calling ``tick`` every
    PROGRESS_EVERY seconds. Waiting here, not inside the solver's native call, lets the main thread's
    signal handlers run at once. Whatever ends the wait early (an exception a signal handler raises)
    aborts the solve before it goes on; and where nothing handles SIGTERM, it raises ``Terminated``
    meanwhile, so that a solver's child process and files are removed on the way out."""
    box: dict[str, object] = {}

    def target() -> None:
        try:
            box["answer"] = work()
        except BaseException as e:  # handed to the waiting thread
            box["error"] = e

    thread = threading.Thread(target=target, name="itmp-solve", daemon=True)
    with _terminate_raises():
        thread.start()
        try:
            while True:
                thread.join(PROGRESS_EVERY)
                if not thread.is_alive():
                    break
                if watch.poll is not None:
                    watch.poll()
                if tick is not None:
                    tick(watch)
        except BaseException:
            watch.abort()
            thread.join(ABORT_WAIT)
            if thread.is_alive():  # still setting up (writing a model): what it started since goes too
                watch.abort()
            raise
    if "error" in box:
        raise box["error"]  # type: ignore[misc]
    return box["answer"]  # type: ignore[return-value]


@contextlib.contextmanager
def _terminate_raises() -> Iterator[None]:
    """SIGTERM raises Terminated for the duration, where its handler is the default (which would end the
    process with a solver still running); a handler someone installed (the command line's) stays."""
    in_main = threading.current_thread() is threading.main_thread()
    if not in_main or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        yield
        return

    def terminate(signum, frame):
        raise Terminated()

    signal.signal(signal.SIGTERM, terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def elapsed_ms(started: float) -> float:
    """Milliseconds since ``started``, a ``time.perf_counter()`` reading."""
    return (time.perf_counter() - started) * 1000.0


class Backend(ABC, Generic[Lowered, Answer]):
    """One lowering of the planning model to one kind of solver, in three stages every back end has:
    ``lower`` (the model in the solver's terms), ``run`` (the solver, under the time limit) and
    ``read_back`` (the answer as a ``Result`` over model variables). ``solve`` chains them, runs the
    solver watched (``watched``), times it (the lowering is not counted) and turns the solver's own
    failures into ``Status.ERROR``.
    """

    name: str
    export_suffixes: tuple[str, ...]
    """File name endings ``export`` writes, e.g. ``(".lp", ".mps")``."""
    failures: tuple[type[Exception], ...] = ()
    """The exceptions by which a stage says the solver failed on the model (an ERROR, not a crash)."""

    def decline_reason(self, model: Model, *, optimise: bool = True) -> str | None:
        """Why this back end cannot solve ``model`` exactly, or None when it can."""
        return None

    @abstractmethod
    def lower(self, model: Model, optimise: bool) -> Lowered:
        """The model in the solver's terms; with ``optimise`` false, any plan will do."""

    @abstractmethod
    def run(self, lowered: Lowered, time_limit: float | None, watch: Watch) -> Answer:
        """The solver on the lowered model, stopped after ``time_limit`` seconds (None: no limit) or by
        ``watch.stop``; it reports its progress to ``watch``."""

    @abstractmethod
    def read_back(self, lowered: Lowered, answer: Answer) -> Result:
        """The solver's answer as a status and values of the model's variables."""

    @abstractmethod
    def export(self, model: Model, path: str) -> None:
        """Write the lowered model in a format chosen by the file's suffix."""

    def solve(
        self,
        model: Model,
        *,
        time_limit: float | None,
        optimise: bool,
        watch: Watch | None = None,
        tick: Callable[[Watch], None] | None = None,
    ) -> Result:
        """Lower, run and read back ``model``; ``solve_ms`` is the solver's time (reading back included).
        ``watch``: how the caller follows and stops the run; ``tick``: called with it every PROGRESS_EVERY s."""
        watch = Watch() if watch is None else watch
        started = time.perf_counter()
        try:
            lowered = self.lower(model, optimise)
            started = time.perf_counter()
            answer = watched(lambda: self.run(lowered, time_limit, watch), watch, tick)
            result = self.read_back(lowered, answer)
        except self.failures as e:
            return Result(Status.ERROR, solve_ms=elapsed_ms(started), message=str(e))
        result.solve_ms = elapsed_ms(started)
        return result
