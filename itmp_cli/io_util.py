"""Files in and out: text input read one way for every kind of file, and atomic output (a reader
sees the old file or the whole new one, never a part)."""

from __future__ import annotations

import errno
import json
import os
import re
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .errors import InputError, SourceLocation

MAX_INPUT_BYTES = 64 * 2**20
"""Largest text input read (64 MiB): a world of 5000 obstacles is 0.3 MB, a plan of 1000 waypoints about
1 MB; beyond this a file is more likely a mistake than an input, and reading it would only fill memory."""
MAX_INT_DIGITS = 18
"""Longest integer literal of any input (a spec, a world, a plan, a manifest): object ids and step bounds
fit, and Python's own limit (4300 digits) is never reached."""
MAX_COLLECTION_DEPTH = 64
"""Deepest nesting of YAML or JSON collections an input may have (a world or a plan needs five or six);
counted before the file is composed, which recurses once per level."""
_CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f]")
"""The control characters no text input may hold: every C0 and C1 one but tab, line feed and carriage return."""


def write_atomic(path: str | Path, text: str) -> None:
    write_atomic_with(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def write_atomic_with(path: str | Path, writer: Callable[[str], None]) -> None:
    """Let ``writer`` fill a temporary file beside ``path`` (same suffix), then rename it into place.

    A symbolic link is followed: the file it names is replaced, the link stays. A target that exists
    and is not a regular file (a pipe, ``/dev/stdout``, a device) is written to directly, since a rename
    would replace it with a file. A folder is refused.
    """
    given = Path(path)
    if given.is_dir():
        raise IsADirectoryError(errno.EISDIR, "is a folder, not a file", str(path))
    if given.exists() and not given.is_file():  # both follow links: /dev/stdout is a link to a pipe
        writer(str(given))
        return
    target = Path(os.path.realpath(given)) if given.is_symlink() else given
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=target.suffix, dir=target.parent or ".")
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it private; outputs get the usual permissions
    try:
        writer(tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


STDIN = "-"
"""The file argument that means standard input (the spec or the world, not both); messages name it ``<stdin>``."""


def source_name(path: str | Path) -> str:
    """How messages name an input: its path, or ``<stdin>`` for ``-``."""
    return "<stdin>" if str(path) == STDIN else str(path)


def read_text(path: str | Path, what: str, error: type[InputError]) -> str:
    """The UTF-8 text of a file, or of standard input for ``-`` (a byte-order mark dropped), or ``error``
    naming the file and, for a bad byte or a control character, its line and column; ``what`` names the
    file in the message ("the spec"). A file over MAX_INPUT_BYTES is refused before it is read."""
    name = source_name(path)
    try:
        if str(path) == STDIN:
            data = sys.stdin.buffer.read(MAX_INPUT_BYTES + 1)
        else:
            with open(path, "rb") as f:
                data = f.read(MAX_INPUT_BYTES + 1)
    except OSError as e:
        raise error(f"cannot read {what}: {e.strerror}", SourceLocation(name, 0, 0)) from None
    if len(data) > MAX_INPUT_BYTES:
        raise error(f"{what} is larger than {MAX_INPUT_BYTES:,} bytes, too large to be an input", SourceLocation(name, 0, 0))
    return decode_text(data, name, what, error)


def decode_text(data: bytes, name: str, what: str, error: type[InputError]) -> str:
    """The UTF-8 text of bytes read from ``name`` (a file or ``<stdin>``), as read_text decodes a file:
    a byte that is not UTF-8 or a control character is ``error`` at its line and column."""
    try:
        text = data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as e:
        before = data[: e.start].decode("utf-8", errors="replace")
        line = before.count("\n") + 1
        column = len(before) - (before.rfind("\n") + 1) + 1
        raise error(
            f"{what} is not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start})", SourceLocation(name, line, column)
        ) from None
    control = _CONTROL.search(text)
    if control is not None:
        raise error(
            f"{what} holds a control character (U+{ord(control.group()):04X}); a text input holds none but tab and line breaks",
            located(text, control.start(), name),
        )
    return text


SHOWN_LINE = 200
"""Longest line a message quotes (with a caret under the spot); a longer one is named by line and column only."""


def located(text: str, offset: int, name: str) -> SourceLocation:
    """The line and column of ``offset`` in ``text``, with its line (control characters shown as ``?``)."""
    line = text.count("\n", 0, offset) + 1
    start = text.rfind("\n", 0, offset) + 1
    end = text.find("\n", offset)
    shown = _CONTROL.sub("?", text[start : end if end >= 0 else len(text)]).rstrip("\r")
    return SourceLocation(name, line, offset - start + 1, shown if len(shown) <= SHOWN_LINE else "")


_JSON_TOKEN = re.compile(r'"(?:[^"\\]|\\.)*"|[\[\]{}]|-?\d+(?:\.\d+)?(?:[eE][+-]?\d+)?|-?Infinity|NaN')
"""What the shape check of a JSON text looks at: strings (skipped whole), brackets, numbers, non-numbers."""


def read_json(path: str | Path, what: str, error: type[InputError]) -> Any:
    """The JSON value of a file, as read_text reads it, with the limits of every input: nesting up to
    MAX_COLLECTION_DEPTH, integers up to MAX_INT_DIGITS digits, no NaN or Infinity (not JSON); each a located ``error``."""
    text, name = read_text(path, what, error), source_name(path)
    depth = 0
    for token in _JSON_TOKEN.finditer(text):
        first = token.group()[0]
        problem = None
        if first in "[{":
            depth += 1
            problem = (
                f"collections are nested more than {MAX_COLLECTION_DEPTH} levels deep" if depth > MAX_COLLECTION_DEPTH else None
            )
        elif first in "]}":
            depth -= 1
        elif token.group().lstrip("-")[0] in "IN":
            problem = f"{token.group()} is not a JSON number"
        elif first != '"' and token.group().lstrip("-").isdigit() and len(token.group().lstrip("-")) > MAX_INT_DIGITS:
            problem = f"the integer has {len(token.group().lstrip('-'))} digits; at most {MAX_INT_DIGITS} are allowed"
        if problem is not None:
            raise error(f"{what}: {problem}", located(text, token.start(), name))
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise error(f"{what} is not JSON: {e.msg}", located(text, e.pos, name)) from None
