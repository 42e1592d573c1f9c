"""itmp: optimized integrated task and motion planning from CLTLB(D) missions."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("itmp")
except PackageNotFoundError:  # running from a source checkout
    __version__ = "0.0.0+source"
