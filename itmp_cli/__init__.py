"""itmp: optimized integrated task and motion planning from CLTLB(D) missions."""

__version__ = "0.1.0"
"""The one place the version is written; pyproject.toml reads it from here."""
