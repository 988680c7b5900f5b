"""The CMM point sources of motion.cmm: a watched folder takes the next new file (not a
copy of an earlier one), imported points by pose, points typed or given at a prompt."""
import shutil
import threading
import time
import warnings

import numpy as np
import pytest

from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.csv_points import write_points_csv
from ThreePlanesWorkbench.motion.cmm import ImportedPoints, PromptSource, WatchedFolder
from ThreePlanesWorkbench.motion.journal import PlannedPose


def test_watched_folder_takes_the_next_new_file(tmp_path, twin):
    folder = tmp_path / "cmm"
    folder.mkdir()
    write_points_csv(str(folder / "old.csv"), twin.measure(np.zeros((1, 6))))
    source = WatchedFolder(str(folder), timeout=5.0, poll=0.01, settle=0.05)
    h = twin.motors_for(np.array([[1.0, 2, 3, 0.5, -0.5, 1]]))

    def cmm_writes():
        time.sleep(0.1)
        write_points_csv(str(folder / "pose7.csv"), twin.measure(h))
    writer = threading.Thread(target=cmm_writes)
    writer.start()
    got = source.acquire(PlannedPose(0, 7, np.zeros(6), h[0]), h[0])
    writer.join()
    assert got.poses() == [7]
    assert {p.source for p in got.planes} == {str(folder / "pose7.csv")}
    quick = WatchedFolder(str(folder), timeout=0.05, poll=0.01)
    with pytest.raises(InputError, match="no new points file within 0.05 s"):
        quick.acquire(PlannedPose(0, 8, np.zeros(6), h[0]), h[0])


def test_imported_and_prompted_points(tmp_path, twin):
    path = str(tmp_path / "all.csv")
    write_points_csv(path, twin.measure(np.zeros((2, 6))))
    imported = ImportedPoints(path)
    assert imported.acquire(PlannedPose(1, 1, np.zeros(6), np.zeros(6)), None).poses() == [1]
    with pytest.raises(InputError, match="pose 5: the imported points have no rows"):
        imported.acquire(PlannedPose(5, 5, np.zeros(6), np.zeros(6)), None)
    # a typo is reported and asked again, then the file is taken
    answers = iter(["", "/no/such/file.csv", path])
    messages = []

    class Out:
        def write(self, text):
            messages.append(text)
    prompt = PromptSource(ask=lambda _: next(answers), out=Out())
    got = prompt.acquire(PlannedPose(1, 1, np.zeros(6), np.zeros(6)), np.zeros(6))
    assert got.poses() == [1] and len(got.planes) == 3
    assert any("no such file or folder" in m for m in messages)
    # points typed in: one plane a line, then an empty line
    m = twin.measure(np.zeros((1, 6)))
    typed = ["type"] + [f"{p.label} " + " ".join(map(str, x)) for p in m.planes for x in p.xyz]
    typed.insert(3, "alpha 1 2")                 # a bad line is refused, not fatal
    answers = iter(typed + [""])
    got = PromptSource(ask=lambda _: next(answers), out=Out()).acquire(
        PlannedPose(4, 4, np.zeros(6), np.zeros(6)), np.zeros(6))
    assert got.poses() == [4]
    assert np.allclose(got.by_pose()[4]["gamma"].xyz, m.by_pose()[0]["gamma"].xyz)
    assert any("is not 'plane x y z'" in m for m in messages)
    paused = PromptSource(ask=lambda _: "pause", out=Out())
    with pytest.raises(InputError, match="paused by the operator"):
        paused.acquire(PlannedPose(1, 1, np.zeros(6), np.zeros(6)), np.zeros(6))


def test_watched_folder_does_not_take_a_copy_of_an_earlier_file(tmp_path, twin):
    folder = tmp_path / "cmm"
    folder.mkdir()
    home = folder / "home.csv"
    write_points_csv(str(home), twin.measure(np.zeros((1, 6))))
    source = WatchedFolder(str(folder), timeout=5.0, poll=0.01, settle=0.05)
    h = twin.motors_for(np.array([[1.0, 2, 3, 0.5, -0.5, 1]]))

    def user_then_cmm():
        time.sleep(0.1)
        shutil.copy(home, folder / "home-copy.csv")    # dropped by mistake
        time.sleep(0.3)
        write_points_csv(str(folder / "pose2.csv"), twin.measure(h))
    writer = threading.Thread(target=user_then_cmm)
    writer.start()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        got = source.acquire(PlannedPose(2, 2, np.zeros(6), h[0]), h[0])
    writer.join()
    assert {p.source for p in got.planes} == {str(folder / "pose2.csv")}
    said = [str(w.message) for w in caught if issubclass(w.category, ThreePlanesWarning)]
    assert len(said) == 1 and "home-copy.csv" in said[0] and f"a copy of {home}" in said[0]
