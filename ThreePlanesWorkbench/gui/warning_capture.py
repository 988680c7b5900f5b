"""The panels' own warnings: ThreePlanesWarning raised by THIS thread's work, nothing else.

``warnings.catch_warnings(record=True)`` swaps the process-wide filters and
``showwarning`` while it is active: used on a worker thread it records every
warning of every thread (FreeCAD's import machinery warns at any time, e.g.
``FemMigrateApp.find_spec() not found``) and races with the GUI thread's own
use of the module. Instead, :func:`install` (called once, on the GUI thread,
when this module is imported) puts one dispatcher in front of
``warnings.showwarning``; :func:`recording` registers a list for the calling
thread only. A :class:`~ThreePlanesWorkbench.core.diagnostics.ThreePlanesWarning`
emitted on a thread that records goes into its list; every other warning goes
on to where it went before (FreeCAD's report view).

``install`` also adds one filter, ``always`` for ThreePlanesWarning only: under
Python's ``default`` action the same warning from the same line is shown once
per process, so a second calibration of the same data would show none.
"""

import threading
import warnings
from contextlib import contextmanager

from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning

_local = threading.local()
_installed = {"previous": None}


def _dispatch(message, category, filename, lineno, file=None, line=None):
    lists = getattr(_local, "lists", None)
    if lists and isinstance(category, type) and issubclass(category, ThreePlanesWarning):
        lists[-1].append(str(message))
        return
    _installed["previous"](message, category, filename, lineno, file, line)


def install():
    """Put the dispatcher in front of ``warnings.showwarning`` (idempotent; GUI thread)."""
    if warnings.showwarning is _dispatch:
        return
    _installed["previous"] = warnings.showwarning
    warnings.showwarning = _dispatch
    warnings.filterwarnings("always", category=ThreePlanesWarning)


@contextmanager
def recording():
    """Collect the texts of the ThreePlanesWarnings this thread emits inside the block.

    Yields the list they go into (in order). Nested blocks record into the
    innermost one. Touches no process-wide state, so it is safe on a worker thread.
    """
    if warnings.showwarning is not _dispatch:
        # Someone replaced showwarning after install (a macro, a catch_warnings block):
        # the GUI thread may put the dispatcher back; a worker must not touch global state,
        # and recording nothing would hide the warnings, so it says so instead.
        if threading.current_thread() is not threading.main_thread():
            raise RuntimeError("warning_capture.install() is not in effect")
        install()
    lists = getattr(_local, "lists", None)
    if lists is None:
        lists = _local.lists = []
    caught = []
    lists.append(caught)
    try:
        yield caught
    finally:
        lists.pop()


install()
