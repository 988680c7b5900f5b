"""Session journal: the append-only, fsync'ed JSON-lines record of a measurement session.

Line 1 is the header (``"record": "session"``: schema, robot parameters, the
plan with every pose's target and displacements, options; made by
:func:`.session_plan.plan_session`). Then one line per event, each appended,
flushed and fsync'ed before the next move:

- ``{"record": "pose", "pose": k, "target": [6], "h_commanded": [6],
  "h_read": [6], "planes": [{"plane", "xyz", "ijk", "source"}], "time"}``; a live
  CMM adds to each plane the probe ball's reported ``"centre"`` of each point,
  the ``"radius"`` the point was compensated with and the ``"tool"``
- ``{"record": "move", "pose": k, "from": [6], "h": [6], "time"}`` before each move
  is sent: where the robot was and where it is going; with a drive model in the
  parameters also ``"up": [6]``, the directions of the motors' last motions once
  it is done (1, 0, or null for unknown)
- ``{"record": "fault", "pose": k, "kind", "message", "stop_sent", "h_known", "time"}``;
  ``h_known`` where the robot stopped, read back after the stop, or null when the
  position is lost (link lost, controller reset, a position-losing alarm)
- ``{"record": "resume", "time"}``, with ``"confirmed_position": [6]`` when the user
  confirmed the controller's position (``--confirm-position``) or ``"homed": true,
  "h": [6]`` when the controller was homed again

Displacements h in mm, pose vectors (mm, deg, bTp), times UTC ISO 8601. A crash
or power cut loses at most the pose in flight; a torn last line (a crash during
the append) is cut off with a warning on the next open. A session resumes from
its journal (the plan is in it, so resume needs no other file) and records every
pose exactly once; :mod:`.session` drives it, and
``usecases/session_export.py`` writes its recorded poses as the SPEC's files.

The journal is the motion layer's, not a reader of ``formats``: what it holds
and gives back are the robot's parameters (``engine``) and the motion limits
(:mod:`.safety`), which ``formats`` sits below.
"""

import datetime
import fcntl
import json
import os
from dataclasses import dataclass

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import collector
from ThreePlanesWorkbench.core.errors import InputError, quoted
from ThreePlanesWorkbench.core.points import PLANE_NAMES, Measurements, PlanePoints
from ThreePlanesWorkbench.formats.atomic import fsync_folder
from ThreePlanesWorkbench.formats.json_limits import load_json
from ThreePlanesWorkbench.formats.text import read_bytes
from ThreePlanesWorkbench.motion.safety import MotionLimits
from ThreePlanesWorkbench.engine.robot.params import RobotParameters

SCHEMA = "threeplanes/session-journal@1"


def timestamp():
    """Now, as a journal record's ``time``: UTC, ISO 8601 to the millisecond."""
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="milliseconds")


@dataclass
class PlannedPose:
    """One pose of the plan: its number, pose vector (mm, deg, bTp) and displacements (mm)."""

    index: int
    number: int
    target: np.ndarray
    h: np.ndarray

def _whole_number(value):
    """Whether a journal's ``pose`` is a pose number (0 and up; not a bool)."""
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _record(raw, path, n):
    """The record (a dict) of the journal line ``raw`` (bytes), line ``n`` of ``path``;
    :class:`InputError` naming them when it is not one."""
    try:
        record = load_json(raw.decode("utf-8"))  # within the readers' depth limit
        if not isinstance(record, dict) or not isinstance(record.get("record"), str):
            raise InputError("not a journal record")
        if record["record"] == "pose" and not _whole_number(record.get("pose")):
            raise InputError(f"pose {quoted(record.get('pose'))} is not a whole number")
    except UnicodeDecodeError as exc:
        raise InputError(f"the journal is corrupt: {exc}", file=path, line=n) from None
    except InputError as exc:
        raise InputError(f"the journal is corrupt: {exc.message}", file=path, line=n) from None
    return record


def read_header(path):
    """The header record (line 1) of the journal ``path``, read without parsing the rest;
    :class:`InputError` naming the file when it cannot be read (the readers' limits) or
    its first line is no journal header."""
    header = _record(read_bytes(path, name="the journal").partition(b"\n")[0], path, 1)
    if header["record"] != "session":
        raise InputError("not a session journal (no header line)", file=path, line=1)
    return header


class Journal:
    """The append-only, fsync'ed session journal (see the module docstring)."""

    def __init__(self, path, header, records):
        self.path = path
        self.header = header
        self.records = records
        self._lock_fd = None

    def lock(self):
        """Take the journal for one running session (an advisory ``flock``, released by
        :meth:`unlock` or by the kernel when the process dies, even by SIGKILL)."""
        if self._lock_fd is not None:
            return
        fd = os.open(self.path, os.O_RDONLY)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise InputError("the journal is in use by another running session",
                             file=self.path) from None
        self._lock_fd = fd

    def unlock(self):
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None

    # -- files ---------------------------------------------------------------------------
    @classmethod
    def create(cls, path, header):
        """Start a new journal; refuse to overwrite one."""
        if os.path.exists(path):
            raise InputError("the journal exists already: resume it or choose another file",
                             file=path)
        folder = os.path.dirname(os.path.abspath(path))
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_APPEND, 0o644)
        try:
            os.write(fd, (json.dumps(header) + "\n").encode("utf-8"))
            os.fsync(fd)
        finally:
            os.close(fd)
        fsync_folder(folder)
        return cls(path, header, [])

    @classmethod
    def open(cls, path, repair=True, diagnostics=None):
        """Read a journal. A torn last line is cut off (told to ``diagnostics``) when ``repair``."""
        diagnostics = collector(diagnostics)
        # Within the readers' size limit; a device (/dev/zero would never end) is refused.
        data = read_bytes(path, name="the journal")
        # Every record ends with its newline, written in one append: bytes after the
        # last newline are a record torn by a crash, anything else must parse.
        complete, _, torn = data.rpartition(b"\n")
        parsed = []
        for n, raw in enumerate(complete.split(b"\n") if complete else [], start=1):
            if raw.strip():
                parsed.append((n, _record(raw, path, n)))
        if not parsed or parsed[0][1].get("record") != "session":
            raise InputError("not a session journal (no header line)", file=path, line=1)
        header = parsed[0][1]
        if header.get("schema") != SCHEMA:
            raise InputError(f"unknown journal schema {header.get('schema')!r}", file=path, line=1)
        # Only a file that is a journal is repaired: a torn tail is cut once the rest
        # has parsed as one (a poses CSV without its last newline stays whole).
        if torn.strip():
            line = complete.count(b"\n") + 2
            diagnostics.warn("the last journal line is incomplete (a crash while writing it); it is "
                             "dropped", file=path, line=line)
            if repair:
                with open(path, "r+b") as f:
                    try:  # never cut a line a running session is writing
                        fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
                    except BlockingIOError:
                        raise InputError("the journal is in use by another running session",
                                         file=path) from None
                    f.truncate(len(complete) + 1)
                    f.flush()
                    os.fsync(f.fileno())
        journal = cls(path, header, [])
        seen = {}
        for n, record in parsed[1:]:
            if record["record"] == "pose":
                if record["pose"] in seen:
                    raise InputError(f"pose {record['pose']} is recorded twice (first on line "
                                     f"{seen[record['pose']]})", file=path, line=n)
                seen[record["pose"]] = n
            journal.records.append(record)
        return journal

    def append(self, record):
        """Append one record and make it durable (flush + fsync) before returning."""
        line = (json.dumps(record) + "\n").encode("utf-8")
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
        try:
            os.write(fd, line)
            os.fsync(fd)
        finally:
            os.close(fd)
        self.records.append(record)

    # -- content --------------------------------------------------------------------------
    def plan(self):
        return [PlannedPose(k, int(p["pose"]), np.array(p["target"], float),
                            np.array(p["h"], float))
                for k, p in enumerate(self.header["plan"])]

    def recorded(self):
        """``{pose number: pose record}`` of the poses recorded so far."""
        return {r["pose"]: r for r in self.records if r["record"] == "pose"}

    def faults(self):
        return [r for r in self.records if r["record"] == "fault"]

    def params(self):
        return RobotParameters.from_dict(self.header["params"], source=self.path)

    def limits(self):
        return MotionLimits(self.header["stroke"], self.header["max_feed"])

    def measurements(self):
        """All recorded probe points as :class:`Measurements` (pose numbers of the plan)."""
        out = Measurements()
        for record in self.recorded().values():
            for plane in record["planes"]:
                fitted = plane.get("fitted")
                out.add(PlanePoints(record["pose"], plane["plane"], np.array(plane["xyz"],
                                                                             float).reshape(-1, 3),
                                    None if plane.get("ijk") is None else np.array(plane["ijk"]),
                                    source=plane.get("source") or self.path,
                                    fitted=None if fitted is None else
                                    (np.array(fitted[0]), np.array(fitted[1]))))
        return out


def planes_record(measurements, pose):
    """The journal form of the three planes of ``pose`` in ``measurements`` (checked)."""
    by_pose = measurements.by_pose()
    if len(by_pose) != 1:
        raise InputError(f"pose {pose}: the points hold {len(by_pose)} poses, expected one")
    planes = next(iter(by_pose.values()))
    missing = [name for name in PLANE_NAMES if name not in planes]
    if missing:
        sources = sorted({p.source for p in planes.values() if p.source})
        raise InputError(f"pose {pose}: plane(s) {', '.join(missing)} missing from the points "
                         f"(found {', '.join(sorted(planes)) or 'none'})",
                         file=", ".join(sources) or None)
    out = []
    for name in PLANE_NAMES:
        p = planes[name]
        if len(p.xyz) < 3 and p.fitted is None:
            raise InputError(f"pose {pose}: plane {name} has {len(p.xyz)} points, at least 3 "
                             f"are needed", file=p.source)
        entry = {"plane": name, "xyz": p.xyz.tolist(),
                 "ijk": None if p.ijk is None else p.ijk.tolist(), "source": p.source}
        if p.fitted is not None:
            entry["fitted"] = [np.asarray(p.fitted[0]).tolist(), np.asarray(p.fitted[1]).tolist()]
        out.append(entry)
    return out
