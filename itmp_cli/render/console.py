"""Rich renderables as plain text: one fixed width, no colour, the same bytes on every terminal."""

from __future__ import annotations

import io

from rich.console import Console, RenderableType

WIDTH = 200


def plain_text(renderable: RenderableType) -> str:
    """The renderable as rich would print it to a colourless terminal ``WIDTH`` columns wide."""
    out = io.StringIO()
    Console(file=out, width=WIDTH, color_system=None, highlight=False, emoji=False).print(renderable)
    return out.getvalue()
