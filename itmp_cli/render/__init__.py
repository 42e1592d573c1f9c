"""Plan renderers: each turns a plan's JSON form into the text of one output format."""

from __future__ import annotations

from typing import Any, Callable

from ..plan import dumps
from .csv import render_csv
from .table import render_table

FORMATS: dict[str, Callable[[dict[str, Any]], str]] = {
    "table": render_table,
    "json": dumps,
    "csv": render_csv,
}

__all__ = ["FORMATS", "render_csv", "render_table"]
