"""``python -m itmp_cli.bench --one ...``: one benchmark run in a child process (see harness)."""

import sys

from .harness import child_main

sys.exit(child_main(sys.argv[1:]))
