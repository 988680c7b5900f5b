"""Where a session's probe points come from: one ``acquire(planned, h_read)`` interface.

Every source returns :class:`~ThreePlanesWorkbench.core.points.Measurements`
holding the three planes (labels mapped to alpha/beta/gamma) of the pose just
driven to; the session renumbers them to the planned pose and checks them.
Bad or missing points raise :class:`InputError`, which pauses the session
(the robot is standing still then).

- :class:`WatchedFolder`: the CMM writes one file per pose (CSV, DMIS, QIF,
  anything :func:`formats.load.read_points` reads) into a folder; the next
  new file whose size has settled is taken.
- :class:`ImportedPoints`: a points file measured beforehand (all poses),
  the rows of each pose selected by number.
- :class:`PromptSource`: asks the operator (stdin) for the file of each pose,
  or for the points typed in.
- :class:`TwinSource`: the digital twin measures its true pose at the read-back
  displacements (tests, rehearsals, the demo).
- :class:`~.ipp_source.IppSource` (a module of its own): a live CMM driven
  over I++ DME.
"""

import hashlib
import os
import re
import sys
import time

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import collector
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.plane_map import map_planes
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints
from ThreePlanesWorkbench.formats.load import read_from_folder, read_points
from ThreePlanesWorkbench.formats.text import read_bytes


def _digest(path):
    """SHA-256 of the file's bytes, or None when the readers would not take it (it cannot
    be read, is a device or is over their size limit: reading it then refuses it)."""
    try:
        return hashlib.sha256(read_bytes(path)).hexdigest()
    except InputError:
        return None


def _mtime(path):
    try:
        return os.path.getmtime(path)
    except OSError:
        return 0.0


def _pose_in_name(path):
    """The last number of a file's name without its extension (``p1b.dmi`` -> 1), or None."""
    numbers = re.findall(r"\d+", os.path.splitext(os.path.basename(path))[0])
    return int(numbers[-1]) if numbers else None


def _renumber(measurements, pose):
    return Measurements([PlanePoints(pose, p.label, p.xyz, p.ijk, p.lines, p.source, p.fitted,
                                     p.compensated, p.probe_radius)
                         for p in measurements.planes])


class WatchedFolder:
    """Take each pose's points from the next new file the CMM writes into ``folder``.

    Files present when the source is made are ignored, so a resumed session
    does not take old files again. A file is taken once its size has not
    changed for ``settle`` s (the CMM finished writing it). A file with the
    same bytes as one already there or taken (a copy of an earlier pose's
    file, dropped by mistake) is not taken: a warning names both, and the wait
    goes on. Waits at most ``timeout`` s per pose (None: forever). That
    warning and the readers' go to ``diagnostics`` (``core.diagnostics``).

    A file whose name holds a number (the last one: ``p1b.dmi`` is pose 1) is that
    pose's file: one named for another pose than the one measured now is not taken
    for it (a warning says so) but kept for the pose it names; a file without a
    number is the next pose's. ``since`` (seconds since the epoch, a resumed
    session's pause) makes files already there but written since then new: the
    file measured again while the session was paused is taken.
    """

    def __init__(self, folder, plane_map=None, timeout=None, poll=0.2, settle=0.3,
                 diagnostics=None, since=None):
        if not os.path.isdir(folder):
            raise InputError("the watched folder does not exist", file=folder)
        self.folder = folder
        self.plane_map = plane_map
        self.diagnostics = collector(diagnostics)
        self.timeout = timeout
        self.poll = poll
        self.settle = settle
        self.seen = {path for path in self._candidates()
                     if since is None or _mtime(path) < since}
        self.held = {}  # pose number -> a settled new file named for that pose
        # The bytes' digest of every file there or taken: {digest: path}.
        self.digests = {}
        for path in sorted(self.seen):
            digest = _digest(path)
            if digest is not None:
                self.digests.setdefault(digest, path)

    def _candidates(self):
        return sorted(os.path.join(self.folder, n) for n in os.listdir(self.folder)
                      if read_from_folder(n))

    def describe(self):
        return f"new files in {self.folder}"

    def acquire(self, planned, h_read):
        deadline = None if self.timeout is None else time.monotonic() + self.timeout
        sizes = {}
        if planned.number in self.held:
            return self._take(self.held.pop(planned.number), planned)
        while True:
            for path in self._candidates():
                if path in self.seen:
                    continue
                try:
                    size = os.path.getsize(path)
                except OSError:
                    continue
                first = sizes.get(path)
                if first is not None and first[0] == size and \
                        time.monotonic() - first[1] >= self.settle:
                    self.seen.add(path)
                    digest = _digest(path)
                    if digest is not None and digest in self.digests:
                        self.diagnostics.warn(
                            f"a copy of {self.digests[digest]}: not taken as pose "
                            f"{planned.number}'s points; waiting for a file the CMM "
                            f"writes anew", file=path)
                        continue
                    self.digests[digest] = path
                    named = _pose_in_name(path)
                    if named is not None and named != planned.number:
                        self.diagnostics.warn(
                            f"named for pose {named}, but pose {planned.number} is measured "
                            f"now: not taken for it (kept for pose {named})", file=path)
                        self.held[named] = path
                        continue
                    return self._take(path, planned)
                if first is None or first[0] != size:
                    sizes[path] = (size, time.monotonic())
            if deadline is not None and time.monotonic() > deadline:
                held = ", ".join(f"{os.path.basename(f)} (pose {n})"
                                 for n, f in sorted(self.held.items()))
                raise InputError(f"pose {planned.number}: no new points file within "
                                 f"{self.timeout:g} s"
                                 + (f" (files named for other poses: {held})" if held else ""),
                                 file=self.folder)
            time.sleep(self.poll)

    def _take(self, path, planned):
        measurements = read_points(path, self.plane_map, diagnostics=self.diagnostics)
        poses = measurements.poses()
        if len(poses) != 1:
            raise InputError(f"expected the points of one pose, found poses {poses}",
                             file=path)
        return _renumber(measurements, planned.number)


class ImportedPoints:
    """Points measured beforehand or typed into a file: pose ``k`` takes that pose's rows."""

    def __init__(self, paths, plane_map=None, diagnostics=None):
        self.measurements = read_points(paths, plane_map, diagnostics=diagnostics)
        self.paths = paths

    def describe(self):
        return f"imported points {self.paths}"

    def acquire(self, planned, h_read):
        planes = [p for p in self.measurements.planes if p.pose == planned.number]
        if not planes:
            raise InputError(f"pose {planned.number}: the imported points have no rows for it",
                             file=str(self.paths))
        return Measurements(planes)


class PromptSource:
    """Ask the operator for each pose's points: the path of a file the CMM wrote, or
    ``type`` to type the points, one ``plane x y z [i j k]`` a line (mm, {m}; commas
    or blanks), ending with an empty line. ``pause`` pauses the session. A bad
    answer is reported and asked again."""

    def __init__(self, plane_map=None, ask=input, out=None, diagnostics=None):
        self.plane_map = plane_map
        self.diagnostics = collector(diagnostics)
        self.ask = ask
        self.out = out or sys.stderr

    def describe(self):
        return "points typed or named at the prompt"

    def _answer(self, text):
        try:
            return self.ask(text).strip()
        except EOFError:
            return "pause"

    def acquire(self, planned, h_read):
        print(f"pose {planned.number} reached (h = {np.round(h_read, 4).tolist()} mm): "
              f"measure the three planes", file=self.out)
        while True:
            answer = self._answer(f"points file of pose {planned.number}, 'type' or 'pause': ")
            if answer.lower() == "pause":
                raise InputError(f"pose {planned.number}: paused by the operator")
            if not answer:
                continue
            try:
                if answer.lower() == "type":
                    measurements = self._typed(planned.number)
                else:
                    measurements = self._from_file(answer, planned.number)
                map_planes(measurements, self.plane_map).require_planes()
                return _renumber(map_planes(measurements, self.plane_map), planned.number)
            except InputError as exc:
                print(f"error: {exc}", file=self.out)

    def _from_file(self, path, pose):
        measurements = read_points(path, diagnostics=self.diagnostics)
        if pose in measurements.poses():
            return Measurements([p for p in measurements.planes if p.pose == pose])
        if len(measurements.poses()) != 1:
            raise InputError(f"pose {pose} is not in the file (poses {measurements.poses()})",
                             file=path)
        return measurements

    def _typed(self, pose):
        rows = {}
        line_number = 0
        while True:
            text = self._answer("  plane x y z [i j k] (empty line: done): ")
            line_number += 1
            if not text or text.lower() == "pause":
                break
            fields = text.replace(",", " ").split()
            try:
                values = [float(v) for v in fields[1:]]
            except ValueError:
                values = []
            if len(values) not in (3, 6) or not np.all(np.isfinite(values)):
                print(f"error: {text!r} is not 'plane x y z' or 'plane x y z i j k'",
                      file=self.out)
                continue
            rows.setdefault(fields[0], []).append((line_number, values))
        out = Measurements()
        for label, entries in rows.items():
            data = [v for _, v in entries]
            with_ijk = all(len(v) == 6 for v in data)
            out.add(PlanePoints(pose, label, [v[:3] for v in data],
                                [v[3:] for v in data] if with_ijk else None,
                                lines=[n for n, _ in entries], source="typed"))
        if not out.planes:
            raise InputError(f"pose {pose}: no points typed")
        return out


class TwinSource:
    """The digital twin's CMM: points of the planes at the twin's TRUE pose for ``h_read``."""

    def __init__(self, twin):
        self.twin = twin

    def describe(self):
        return f"digital twin (seed {self.twin.seed})"

    def acquire(self, planned, h_read):
        return _renumber(self.twin.measure(np.atleast_2d(h_read)), planned.number)
