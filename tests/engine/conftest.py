"""Engine tests run under Debian's /usr/bin/python3 without FreeCAD; the checkout is the import root.

The tests' own helpers (``cli_runner``, ``grblhal_firmware``, ``twin_poses``,
``three_plane_corner``) import from this folder.
Tests marked ``slow`` (Monte-Carlo runs, end-to-end sessions) run in ``make test``;
``-m "not slow"`` leaves them out of a quick run. A module marked slow as a whole
(``pytestmark``: its cases share one long fixture, as the grblHAL firmware's sessions,
about a hundred seconds of waiting on a 50 bytes/s serial line) is collected first, so
that ``make test-engine``'s ``--dist loadfile`` hands it to a worker at once: it waits
beside the rest of the level instead of after it.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
for folder in (ROOT, HERE):
    if folder not in sys.path:
        sys.path.insert(0, folder)


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: a Monte-Carlo or end-to-end case (seconds of CPU); "
                                       "run by make test, left out by -m 'not slow'")


def _slow_as_a_whole(item):
    marks = getattr(item.module, "pytestmark", [])
    return any(mark.name == "slow" for mark in (marks if isinstance(marks, list) else [marks]))


def pytest_collection_modifyitems(config, items):
    items.sort(key=lambda item: not _slow_as_a_whole(item))  # stable: the rest keep order
