"""The fuzzer: generated and mutated inputs of every kind, run through the command line, none of which may
end in "internal error" or in a plan the checker refuses (docs/reliability.md, "The fuzz test").

``cases.py`` makes the inputs, ``run.py`` runs one case and judges its outcome, ``test_fuzz.py`` runs a few
hundred with a fixed seed in the suite, ``test_regressions.py`` runs every input that once failed, and
``python -m tests.fuzz --cases N`` runs the long version.
"""
