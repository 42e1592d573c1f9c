"""The mission language: syntax tree, parser and formatter."""

from .format import format_formula, format_number, format_point, format_term
from .parser import load_formula, parse_formula

__all__ = ["format_formula", "format_number", "format_point", "format_term", "load_formula", "parse_formula"]
