"""The run's clock: when it started, the deadline every stage shares, the request to stop early (a
signal), and the timer that holds the Python work of the exact geometry to both (a solver is handed
what time is left instead, and is stopped through its watch)."""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Iterator

from ..backends.base import Watch
from ..errors import SolverError

TIME_LIMIT = "time limit"
"""What stopped a search that ran out of time (a plan's ``stopped_by``); a signal is named as such: ``SIGINT``."""
PHRASES = {TIME_LIMIT: "the time limit", "SIGINT": "SIGINT (Ctrl-C)"}


def phrase(cause: str) -> str:
    """What stopped a search, as a message says it: ``the time limit``, ``SIGINT (Ctrl-C)``, ``SIGTERM``."""
    return PHRASES.get(cause, cause)


class Expired(BaseException):
    """Ends the geometry's Python work; not an Exception, so no ``except Exception`` on the way can swallow it."""


class Stop:
    """A request to end the run early, made by a signal handler: the search ends as at its time limit,
    with the best checked plan so far. The solve running then is stopped through its ``Watch``; the
    exact geometry, which polls nothing, is interrupted where it stands (``Clock.interrupting``)."""

    def __init__(self) -> None:
        self.reason: str | None = None
        """The signal that asked to stop (``SIGINT``, ``SIGTERM``), None while none has."""
        self._watch: Watch | None = None
        self.raises = False
        """A request raises ``Expired`` where it is handled: the Python work it interrupts polls nothing."""

    def request(self, reason: str) -> None:
        """Stop: called from the main thread's signal handler."""
        if self.reason is None:
            self.reason = reason
        if self._watch is not None:
            self._watch.stop()
        if self.raises:
            raise Expired()

    @contextlib.contextmanager
    def watching(self, watch: Watch) -> Iterator[None]:
        """``watch``'s solve is the one a request stops (at once, if one came before)."""
        self._watch = watch
        if self.reason is not None:
            watch.stop()
        try:
            yield
        finally:
            self._watch = None


class Clock:
    """When the run started (``time.monotonic()``), when its time limit runs out (None: never), and the
    request to stop early that the command line's signal handlers make (``stop``).

    The command line starts the clock before loading the files: loading is part of the run.
    """

    def __init__(self, time_limit: float | None, started: float | None = None, stop: Stop | None = None):
        self.started = time.monotonic() if started is None else started
        self.deadline = None if time_limit is None else self.started + time_limit
        self.stop = Stop() if stop is None else stop

    def elapsed(self) -> float:
        """Seconds since the run started (the geometry included)."""
        return time.monotonic() - self.started

    def out_of_time(self) -> bool:
        return self.deadline is not None and time.monotonic() >= self.deadline

    def stopped(self) -> bool:
        """The time is up or a stop was asked for: no new solve starts."""
        return self.stop.reason is not None or self.out_of_time()

    def limited(self) -> bool:
        """Something may cut a solve short: a time limit, or a stop already asked for."""
        return self.deadline is not None or self.stop.reason is not None

    def cause(self) -> str:
        """What stops the run early: the signal that asked to, else the time limit."""
        return self.stop.reason or TIME_LIMIT

    def why(self) -> str:
        """``cause`` as a message says it."""
        return phrase(self.cause())

    def remaining(self) -> float | None:
        """Seconds left for a solve, at least 0.01 (a solver reads 0 as no limit); None without a limit."""
        if self.deadline is None:
            return None
        return max(self.deadline - time.monotonic(), 0.01)

    @contextlib.contextmanager
    def interrupting(self, where: str) -> Iterator[None]:
        """Stop the Python work inside at the deadline, or at a stop request, with SolverError naming
        what stopped it ``where``.

        For the exact geometry, which runs in Python and polls no clock: a timer signal interrupts it,
        and so does a stop request (its handler runs in this thread). Only in the main thread, where
        signals are delivered; elsewhere the work runs to its end.
        """
        if threading.current_thread() is not threading.main_thread():
            yield
            return
        if self.stop.reason is not None:
            raise SolverError(f"{self.why()} stopped the run {where}")

        def expire(signum, frame):
            raise Expired()

        timed = self.deadline is not None
        if timed:
            previous = signal.signal(signal.SIGALRM, expire)
            signal.setitimer(signal.ITIMER_REAL, max(self.deadline - time.monotonic(), 0.001))
        self.stop.raises = True
        try:
            yield
            self.stop.raises = False  # inside the try: a signal just before it is still caught
            if timed:
                signal.setitimer(signal.ITIMER_REAL, 0)
        except Expired:
            raise SolverError(f"{self.why()} {'ran out' if self.stop.reason is None else 'stopped the run'} {where}") from None
        finally:
            self.stop.raises = False
            if timed:
                signal.setitimer(signal.ITIMER_REAL, 0)
                signal.signal(signal.SIGALRM, previous)
