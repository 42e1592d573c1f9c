"""Exception hierarchy; each class carries the exit code the command line returns."""

from __future__ import annotations

from dataclasses import dataclass


class ItmpError(Exception):
    """Base of every error the tool reports to a user instead of a traceback."""

    exit_code = 3


class InputError(ItmpError):
    """Invalid input: usage, spec syntax, world schema, unknown names (exit 2)."""

    exit_code = 2


@dataclass
class SourceLocation:
    """Where in a text file a problem is, for messages with a caret."""

    path: str
    line: int
    """From 1; 0 for the file as a whole."""
    column: int
    text: str = ""

    def render(self) -> str:
        if self.line < 1:  # the file as a whole, e.g. one that cannot be read
            return self.path
        head = f"{self.path}:{self.line}:{self.column}"
        if not self.text:
            return head
        caret = " " * (self.column - 1) + "^"
        return f"{head}\n  {self.text}\n  {caret}"


class LocatedInputError(InputError):
    """An input error at a known place of a file."""

    def __init__(self, message: str, location: SourceLocation | None = None):
        self.message = message
        self.location = location
        super().__init__(self.__str__())

    def __str__(self) -> str:
        if self.location is None:
            return self.message
        head, _, rest = self.location.render().partition("\n")
        return f"{head}: {self.message}" + (f"\n{rest}" if rest else "")


class SpecError(LocatedInputError):
    """The mission text is malformed or refers to something that does not exist."""


class WorldError(LocatedInputError):
    """The world file is malformed or inconsistent."""


class NoPlanError(ItmpError):
    """The mission cannot be achieved within the horizon (exit 1)."""

    exit_code = 1


class SolverError(ItmpError):
    """The solver failed, or stopped at a limit with no plan (exit 3)."""

    exit_code = 3


class VerificationError(ItmpError):
    """A plan failed the independent check (exit 4)."""

    exit_code = 4

    def __init__(self, message: str, violations: list[str]):
        self.violations = violations
        super().__init__(message + "".join(f"\n  - {v}" for v in violations))


class Terminated(BaseException):
    """SIGTERM arrived while a solver ran as a child process: raised so that the child is ended and its
    files removed on the way out (exit 143, as a shell reports a process ended by SIGTERM)."""

    exit_code = 143
