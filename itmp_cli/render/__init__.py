"""Plan renderers: each turns a plan's JSON form into the text of one output format."""

from __future__ import annotations

from typing import Any

FORMATS = ("table", "json", "csv")


def render(format_name: str, plan: dict[str, Any]) -> str:
    """The plan in one of FORMATS; each renderer is imported only when asked for."""
    if format_name == "table":
        from .table import render_table

        return render_table(plan)
    if format_name == "csv":
        from .csv import render_csv

        return render_csv(plan)
    if format_name == "json":
        from ..plan import dumps

        return dumps(plan)
    raise ValueError(f"unknown format {format_name!r}")
