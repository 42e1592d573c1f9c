"""``itmp bench``: generated scenario families planned with several solvers, each run timed in a fresh
child process, and one report (docs/benchmarks.md).

``scenarios.py`` generates the families, ``config.py`` says what a bench runs, ``runs.py`` makes each
run a job of the shared runner (``jobs/``: resume, engines), ``isolate.py`` starts the child process
that ``measure.py`` times the run in, ``report.py`` writes the table, the report file and the plot,
and ``reference_z3.py`` is the hand-written Z3 model of the fairness check.
"""
