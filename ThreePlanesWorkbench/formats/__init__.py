"""Readers and writers: the SPEC's CSV/JSON files and CMM formats (numpy only).

Every reader raises :class:`ThreePlanesWorkbench.core.errors.InputError` naming the
file and line (or XML element) for bad input; every writer writes atomically.
"""
