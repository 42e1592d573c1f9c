"""The run's clock: when it started, the deadline every stage shares, and the timer that holds the
Python work of the exact geometry to it (a solver is handed what time is left instead)."""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Iterator

from ..errors import SolverError


class Clock:
    """When the run started (``time.monotonic()``) and when its time limit runs out (None: never).

    The command line starts the clock before loading the files: loading is part of the run.
    """

    def __init__(self, time_limit: float | None, started: float | None = None):
        self.started = time.monotonic() if started is None else started
        self.deadline = None if time_limit is None else self.started + time_limit

    def elapsed(self) -> float:
        """Seconds since the run started (the geometry included)."""
        return time.monotonic() - self.started

    def out_of_time(self) -> bool:
        return self.deadline is not None and time.monotonic() >= self.deadline

    def remaining(self) -> float | None:
        """Seconds left for a solve, at least 0.01 (a solver reads 0 as no limit); None without a limit."""
        if self.deadline is None:
            return None
        return max(self.deadline - time.monotonic(), 0.01)

    @contextlib.contextmanager
    def interrupting(self, message: str) -> Iterator[None]:
        """Stop the Python work inside at the deadline with SolverError(``message``).

        For the exact geometry, which runs in Python and polls no clock: a timer signal interrupts it.
        Only in the main thread, where signals are delivered; elsewhere the work runs to its end.
        """
        if self.deadline is None or threading.current_thread() is not threading.main_thread():
            yield
            return

        class Expired(BaseException):
            """Not an Exception, so no ``except Exception`` on the way can swallow it."""

        def expire(signum, frame):
            raise Expired()

        previous = signal.signal(signal.SIGALRM, expire)
        signal.setitimer(signal.ITIMER_REAL, max(self.deadline - time.monotonic(), 0.001))
        try:
            yield
            signal.setitimer(signal.ITIMER_REAL, 0)  # inside the try: an alarm just before it is still caught
        except Expired:
            raise SolverError(message) from None
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
