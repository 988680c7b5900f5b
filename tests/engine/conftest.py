"""Engine tests run under Debian's /usr/bin/python3 without FreeCAD; the checkout is the import root.

The tests' own helpers (``cli_runner``, ``grblhal_firmware``, ``twin_poses``,
``three_plane_corner``, ``reader_fuzzing``) import from this folder.
Tests marked ``slow`` (Monte-Carlo runs, end-to-end sessions) run in ``make test``;
``-m "not slow"`` leaves them out of a quick run. A module marked slow as a whole
(``pytestmark``: its cases share one long fixture, as the grblHAL firmware's sessions,
about a hundred seconds of waiting on a 50 bytes/s serial line) is collected first, so
that ``make test-engine``'s ``--dist loadfile`` hands it to a worker at once: it waits
beside the rest of the level instead of after it.

Hypothesis draws the same examples on every run (its ``reproducible`` profile: a seed
from each test's own code, no example database), so that a run in CI is reproducible
and a failure seen once is seen again; ``--hypothesis-profile=random`` draws new ones
(a long hunt: ``TP_FUZZ_EXAMPLES=5000 make test-engine
PYTEST_ARGS=--hypothesis-profile=random``).
"""
import os
import sys

import numpy as np
import pytest
from hypothesis import settings

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
for folder in (ROOT, HERE):
    if folder not in sys.path:
        sys.path.insert(0, folder)
# Imported once the checkout is on the path.
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from cli_runner import run_cli

settings.register_profile("reproducible", derandomize=True, database=None)
settings.register_profile("random", derandomize=False, database=None)
settings.load_profile("reproducible")


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    """``simulate``'s folder of 6 poses besides home (seed 7), one a module: points.csv,
    motors.csv, true_poses.csv, nominal.json, truth.json."""
    folder = tmp_path_factory.mktemp("campaign") / "campaign"
    run = run_cli("simulate", "--out", folder, "--poses", 6, "--seed", 7)
    assert run.returncode == 0, run.stderr
    return folder


@pytest.fixture(scope="module")
def twin():
    """The digital twin of seed 11 the motion and drive tests measure with, one a module."""
    return make_twin(seed=11)


@pytest.fixture(scope="module")
def plan(twin, request):
    """(pose numbers, poses): pose 0 = home, then ``POSES - 1`` (the module's constant)
    random poses of ``twin`` within +-8 mm / +-4 deg, reachable within the strokes."""
    count = request.module.POSES
    return np.arange(count), np.vstack([np.zeros(6), twin.random_poses(count - 1)])


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: a Monte-Carlo or end-to-end case (seconds of CPU); "
                                       "run by make test, left out by -m 'not slow'")


def _slow_as_a_whole(item):
    marks = getattr(item.module, "pytestmark", [])
    return any(mark.name == "slow" for mark in (marks if isinstance(marks, list) else [marks]))


def pytest_collection_modifyitems(config, items):
    items.sort(key=lambda item: not _slow_as_a_whole(item))  # stable: the rest keep order
