"""The long fuzz run: ``python -m tests.fuzz --cases 10000`` from the checkout's root (docs/reliability.md).

Cases are drawn class by class in turn, each class from its own seeded generator, so a run of N cases
holds the first cases of every shorter run. A case that fails is written to ``--keep`` (one folder each,
with the command in ``args.json``) for tests/data/regressions/; the exit code is 1 when any failed.
"""

from __future__ import annotations

import argparse
import collections
import json
import random
import sys
import time
from pathlib import Path

from .cases import CLASSES
from .run import fault, run, write


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.fuzz", description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=1000, help="how many cases in all (default 1000)")
    parser.add_argument("--seed", default="itmp-fuzz", help="the seed of every class's generator")
    parser.add_argument("--classes", default=",".join(CLASSES), help=f"comma-separated, of {', '.join(CLASSES)}")
    parser.add_argument("--keep", type=Path, default=Path("fuzz-failures"), help="folder for failing cases")
    options = parser.parse_args(argv)
    kinds = options.classes.split(",")
    generators = {kind: random.Random(f"{options.seed}-{kind}") for kind in kinds}
    tally: dict[str, collections.Counter[int]] = {kind: collections.Counter() for kind in kinds}
    failures = 0
    started = time.monotonic()
    for number in range(options.cases):
        kind = kinds[number % len(kinds)]
        case = CLASSES[kind](generators[kind])
        outcome = run(case)
        tally[kind][outcome.exit_code] += 1
        problem = fault(case, outcome)
        if problem is not None:
            failures += 1
            folder = options.keep / f"{kind}-{number}"
            folder.mkdir(parents=True, exist_ok=True)
            write(case, folder)
            (folder / "args.json").write_text(json.dumps({"args": case.args(), "problem": problem, "stderr": outcome.stderr}))
            print(f"case {number} ({kind}): {problem}: {outcome.stderr[:300]!r}", file=sys.stderr, flush=True)
        if (number + 1) % 500 == 0:
            print(f"{number + 1} cases, {failures} failed, {time.monotonic() - started:.0f} s", file=sys.stderr, flush=True)
    for kind, counts in tally.items():
        print(f"{kind:12} {sum(counts.values()):6} cases, exits {dict(sorted(counts.items()))}")
    print(f"{options.cases} cases, {failures} failed, {time.monotonic() - started:.0f} s")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
