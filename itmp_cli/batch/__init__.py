"""``itmp batch``: many missions, each planned once in a worker that imports the planner once.

``manifest.py`` turns a manifest (CSV, YAML, or a folder of spec/world pairs) into checked tasks,
``worker.py`` plans one task, ``runner.py`` keeps the results folder (one file per mission, the
summary, resume), and each engine spreads tasks over workers: ``local.py`` (processes on this
machine) and ``dask_engine.py`` (a Dask cluster). docs/batch.md is the user's guide.
"""
