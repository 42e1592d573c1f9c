"""Jobs and the runner that ``itmp batch`` and ``itmp bench`` share (docs/batch.md).

``job.py`` says what a job is (a name, a key of its inputs for resume, a ``run`` a worker calls),
``runner.py`` runs jobs into a results folder (resume by key, progress, Ctrl-C and SIGTERM), and each
engine spreads them over workers: ``local.py`` (processes on this machine) and ``dask_engine.py``
(dask.distributed, imported only when used). This package knows no mission and no benchmark: it
builds on ``errors``, ``io_util`` and ``plan`` only.
"""
