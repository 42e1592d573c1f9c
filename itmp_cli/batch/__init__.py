"""``itmp batch``: many missions, each planned once in a worker that imports the planner once.

``manifest.py`` turns a manifest (CSV, YAML, or a folder of spec/world pairs) into checked tasks,
``worker.py`` holds the task (a job of the shared runner, ``jobs/``) and plans it, and
``results.py`` keeps the results folder (one file per mission, the summary). Engines, resume and
interrupts are the runner's. docs/batch.md is the user's guide.
"""
