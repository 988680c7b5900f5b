"""The session journal (motion.journal): a torn last line cut off, a pose recorded twice and a
file that is no journal refused, on real files a real session through the simulator wrote."""
import json
import os
import warnings

import pytest

from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.text import MAX_FILE_BYTES
from ThreePlanesWorkbench.motion.cmm import TwinSource
from ThreePlanesWorkbench.motion.dialects import open_controller
from ThreePlanesWorkbench.motion.journal import Journal
from ThreePlanesWorkbench.motion.safety import MotionLimits
from ThreePlanesWorkbench.motion.session import MeasurementSession
from ThreePlanesWorkbench.motion.session_plan import plan_session

TIME_FACTOR = 0.01
# A reply takes microseconds; 1 s leaves room for a loaded machine.
FAST = {"reply_timeout": 1.0, "poll_interval": 0.005}
POSES = 21   # the plan fixture's (conftest.py): home and 20 poses


def new_journal(tmp_path, twin, plan, name="session.jsonl"):
    limits = MotionLimits.for_params(twin.nominal, max_feed=3000.0)
    return Journal.create(str(tmp_path / name), plan_session(twin.nominal, *plan, limits,
                                                             port="test"))


def test_journal_torn_tail_is_dropped_and_duplicates_refused(tmp_path, twin, plan):
    journal = new_journal(tmp_path, twin, plan)
    controller = open_controller(f"tpsim://torn?time_factor={TIME_FACTOR}", **FAST)
    session = MeasurementSession(journal, controller, TwinSource(twin))
    for _ in range(2):
        planned = session.next_pose()
        h = session.drive(planned)
        session.record(planned, h, session.measure(planned, h))
    controller.close()
    size = os.path.getsize(journal.path)
    with open(journal.path, "ab") as f:
        f.write(b'{"record": "pose", "pose": 2, "tar')     # a crash in mid-append
    # while a session holds the journal, nobody cuts its last line
    with pytest.warns(ThreePlanesWarning, match="incomplete"), \
            pytest.raises(InputError, match="in use by another running session"):
        Journal.open(journal.path)
    session.close()
    with pytest.warns(ThreePlanesWarning, match="incomplete"):
        reopened = Journal.open(journal.path)
    assert sorted(reopened.recorded()) == [0, 1]
    assert os.path.getsize(journal.path) == size          # cut back to the last full record
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Journal.open(journal.path)                        # clean now
    lines = open(journal.path).read().splitlines()
    with open(journal.path, "a") as f:
        f.write(next(line for line in lines if '"record": "pose"' in line) + "\n")
    with pytest.raises(InputError, match="pose 0 is recorded twice"):
        Journal.open(journal.path)
    with pytest.raises(InputError, match="exists already"):
        Journal.create(journal.path, json.loads(lines[0]))


def test_a_file_that_is_not_a_journal_is_refused_and_left_whole(tmp_path):
    # A poses CSV without its last newline looks like a journal with a torn last line:
    # it must be refused before any repair cuts that line off.
    path = tmp_path / "poses.csv"
    path.write_bytes(b"pose,x,y,z,phi,theta,psi\n0,0,0,0,0,0,0\n1,1,0,0,0,0,0")
    before = path.read_bytes()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(InputError, match="the journal is corrupt"):
            Journal.open(str(path))
    assert path.read_bytes() == before
    assert not [w for w in caught if issubclass(w.category, ThreePlanesWarning)]


def test_a_device_an_oversized_or_a_missing_journal_is_refused_before_reading(tmp_path):
    # /dev/zero would never end; a sparse file over the readers' limit is refused by its
    # size, before a byte of it is read (it occupies no disk).
    with pytest.raises(InputError, match="a device, not a file") as refused:
        Journal.open("/dev/zero")
    assert refused.value.file == "/dev/zero"
    big = tmp_path / "big.jsonl"
    with open(big, "wb") as f:
        f.truncate(MAX_FILE_BYTES + 1)
    with pytest.raises(InputError, match=f"{MAX_FILE_BYTES + 1} bytes: over the limit"):
        Journal.open(str(big))
    with pytest.raises(InputError, match="cannot read the journal: No such file"):
        Journal.open(str(tmp_path / "missing.jsonl"))
