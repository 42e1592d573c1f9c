"""``python -m itmp_cli.bench --one ...``: one benchmark run in a child process (see measure.py)."""

import sys

from .measure import child_main

sys.exit(child_main(sys.argv[1:]))
