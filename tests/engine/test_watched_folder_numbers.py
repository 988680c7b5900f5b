"""The watched CMM folder takes a pose's file by the pose number in its name: after a
pause and resume, the re-measured ``p1b`` is pose 1's and ``p2`` pose 2's, with a
warning when a file's number and the pose measured now differ (the fault this guards: ``p1b.dmi``
ignored, ``p2.dmi`` recorded as pose 1 and every later pose shifted by one)."""
import os
import threading
import time

import numpy as np
import pytest

from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.formats.csv_points import write_points_csv
from ThreePlanesWorkbench.motion.cmm import WatchedFolder
from ThreePlanesWorkbench.motion.journal import PlannedPose


@pytest.fixture(scope="module")
def twin():
    return make_twin(seed=4)


def _pose(number, h):
    return PlannedPose(number, number, np.zeros(6), h)


def _points_of(got):
    return {os.path.basename(p.source) for p in got.planes}


def test_a_file_named_for_another_pose_is_kept_for_it_with_a_warning(tmp_path, twin):
    folder = tmp_path / "cmm"
    folder.mkdir()
    diagnostics = Diagnostics()
    source = WatchedFolder(str(folder), timeout=5.0, poll=0.01, settle=0.05,
                           diagnostics=diagnostics)
    h = twin.motors_for(np.array([[1.0, 2, 3, 0.5, -0.5, 1], [2.0, -1, 1, 0, 0.5, -1]]))

    def cmm_writes():  # the CMM went on to pose 2 before pose 1 was measured again
        time.sleep(0.1)
        write_points_csv(str(folder / "p2.csv"), twin.measure(h[1:]))
        time.sleep(0.3)
        write_points_csv(str(folder / "p1b.csv"), twin.measure(h[:1]))
    writer = threading.Thread(target=cmm_writes)
    writer.start()
    first = source.acquire(_pose(1, h[0]), h[0])
    writer.join()
    assert _points_of(first) == {"p1b.csv"} and first.poses() == [1]
    said = [str(d) for d in diagnostics]
    assert len(said) == 1 and said[0].endswith(
        "p2.csv: named for pose 2, but pose 1 is measured now: not taken for it (kept for "
        "pose 2)")
    second = source.acquire(_pose(2, h[1]), h[1])  # at once: the file is there
    assert _points_of(second) == {"p2.csv"} and second.poses() == [2]


def test_a_resumed_session_takes_the_file_measured_again_while_paused(tmp_path, twin):
    folder = tmp_path / "cmm"
    folder.mkdir()
    h = twin.motors_for(np.array([[1.0, 2, 3, 0.5, -0.5, 1]]))
    write_points_csv(str(folder / "p1.csv"), twin.measure(h))   # the bad one, then a pause
    paused_at = time.time()
    os.utime(folder / "p1.csv", (paused_at - 60, paused_at - 60))
    write_points_csv(str(folder / "p1b.csv"), twin.measure(h))  # measured again
    source = WatchedFolder(str(folder), timeout=2.0, poll=0.01, settle=0.05,
                           since=paused_at - 1)
    got = source.acquire(_pose(1, h[0]), h[0])
    assert _points_of(got) == {"p1b.csv"}
    # without since (a new session), files already there stay old
    fresh = WatchedFolder(str(folder), timeout=0.1, poll=0.01, settle=0.05)
    with pytest.raises(InputError, match="pose 1: no new points file within 0.1 s"):
        fresh.acquire(_pose(1, h[0]), h[0])


def test_the_timeout_names_the_files_kept_for_other_poses(tmp_path, twin):
    folder = tmp_path / "cmm"
    folder.mkdir()
    source = WatchedFolder(str(folder), timeout=0.6, poll=0.01, settle=0.05,
                           diagnostics=Diagnostics())
    h = twin.motors_for(np.array([[1.0, 2, 3, 0.5, -0.5, 1]]))
    write_points_csv(str(folder / "meas_1.csv"), twin.measure(h))
    with pytest.raises(InputError, match=r"pose 0: no new points file within 0.6 s \(files "
                                         r"named for other poses: meas_1.csv \(pose 1\)\)"):
        source.acquire(_pose(0, h[0]), h[0])
