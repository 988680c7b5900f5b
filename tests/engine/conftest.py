"""Engine tests run under Debian's /usr/bin/python3 without FreeCAD; the checkout is the import root.

The tests' own helpers (``cli_runner``, ``grblhal_firmware``) import from this folder.
Tests marked ``slow`` (Monte-Carlo runs, end-to-end sessions) run in ``make test``;
``-m "not slow"`` leaves them out of a quick run.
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
