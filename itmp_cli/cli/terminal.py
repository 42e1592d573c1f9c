"""What every command shares: one line on stderr, every error to its message and exit code, the checks
of options typer cannot make, and writing the result (stdout carries only the result)."""

from __future__ import annotations

import contextlib
import math
import os
import signal
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from ..errors import InputError, ItmpError, Terminated
from ..io_util import write_atomic
from ..render import FORMATS

if TYPE_CHECKING:
    from ..planning.clock import Stop


def say(message: str) -> None:
    """One line on stderr, as it is: warnings, progress and errors (stdout is for the result only)."""
    sys.stderr.write(message + "\n")
    sys.stderr.flush()


def silent(_message: str) -> None:
    """What ``--quiet`` says: nothing."""


def warner(quiet: bool) -> Callable[[str], None]:
    """Where warnings go: stderr as ``warning: ...``, or nowhere with ``--quiet``."""
    return silent if quiet else lambda warning: say(f"warning: {warning}")


def shows_progress(quiet: bool, progress: bool) -> bool:
    """Progress goes to a terminal, or anywhere with ``--progress``; never with ``--quiet``."""
    return not quiet and (progress or sys.stderr.isatty())


@contextlib.contextmanager
def reported() -> Iterator[None]:
    """Turn every error into a message on stderr and its exit code; never a traceback. Formulas as deep
    as the parser accepts get the recursion room they need (spec.parser.RECURSION_ROOM)."""
    from ..spec.parser import RECURSION_ROOM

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


@contextlib.contextmanager
def stopping(stop: Stop, quiet: bool) -> Iterator[None]:
    """The first SIGINT (Ctrl-C) or SIGTERM ends the search as its time limit would, with the best checked
    plan so far (``stop``, planning/clock.py); a second one aborts at once (exit 130 or 143, ``reported``).
    In the main thread only, where signals arrive."""

    def handle(signum: int, frame) -> None:
        if stop.reason is not None:
            raise KeyboardInterrupt() if signum == signal.SIGINT else Terminated()
        name = signal.Signals(signum).name
        if not quiet:  # os.write: a handler may run while the main thread is inside sys.stderr's write
            again = "Ctrl-C again" if signum == signal.SIGINT else f"a second {name}"
            os.write(2, f"itmp: {name}: ending the search with the best plan so far ({again} aborts)\n".encode())
        stop.request(name)

    signals = (signal.SIGINT, signal.SIGTERM)
    previous = {s: signal.signal(s, handle) for s in signals}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def format_name(name: str) -> str:
    """Validate ``--format`` while parsing, with the choices in the message."""
    if name not in FORMATS:
        raise typer.BadParameter(f"'{name}' is not one of {', '.join(FORMATS)}")
    return name


def seconds(value: float | None) -> float | None:
    """``--time-limit``: a finite number of seconds (``nan`` and ``inf`` slip past a range check)."""
    if value is not None and not math.isfinite(value):
        raise typer.BadParameter(f"'{value}' is not a finite number of seconds")
    if value is not None and value < 0.01:
        raise typer.BadParameter(f"{value:g} s is too short: give at least 0.01")
    return value


def solver_option(name: str) -> str:
    """``--solver`` checked while parsing (backends.solver_name), so a bad name is a usage error like any other option's."""
    from ..backends import solver_name

    try:
        return solver_name(name)
    except InputError as e:
        raise typer.BadParameter(str(e)) from None


def check_writable(path: Path | None, option: str) -> None:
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


def emit(text: str, output: Path | None) -> None:
    """The result: on stdout, or written atomically to ``output``."""
    if output is None:
        sys.stdout.write(text)
        sys.stdout.flush()
    else:
        try:
            write_atomic(output, text)
        except OSError as e:
            raise InputError(f"cannot write {output}: {e.strerror}") from None
