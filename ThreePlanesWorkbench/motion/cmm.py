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
- :class:`IppSource`: a live CMM driven over I++ DME (:mod:`.ipp`). The points
  to touch are those of a home measurement (with their probe vectors); at
  pose k they are carried by ``mTp(home) . bTp(k) . inverse(mTp(home))``,
  the planned pose seen from the CMM, and touched with ``PtMeas``.
"""

import hashlib
import os
import re
import sys
import time

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import collector
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import PLANE_NAMES, Measurements, PlanePoints
from ThreePlanesWorkbench.engine.measure.campaign_frames import measured_frames
from ThreePlanesWorkbench.engine.measure.planes import fit_plane
from ThreePlanesWorkbench.engine.measure.rotations import invert_transform, pose_to_matrix
from ThreePlanesWorkbench.formats.load import read_from_folder, read_points
from ThreePlanesWorkbench.motion.faults import CmmError
from ThreePlanesWorkbench.motion.probe_touch import surface_point
from ThreePlanesWorkbench.motion.probe_path import DEFAULT_CLEARANCE_MM, CornerPath, corner_of


def _digest(path):
    """SHA-256 of the file's bytes, or None when it cannot be read."""
    try:
        with open(path, "rb") as f:
            return hashlib.sha256(f.read()).hexdigest()
    except OSError:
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
                measurements.mapped(self.plane_map).require_planes()
                return _renumber(measurements.mapped(self.plane_map), planned.number)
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


class IppSource:
    """Touch the planes with a live CMM (:class:`~.ipp.IppClient`) at every pose.

    ``home_points``: Measurements of one home pose (labels alpha/beta/gamma, probe
    vectors ``ijk`` required) giving where to touch; at pose k they are carried by
    ``D = mTp(home) bTp(k) mTp(home)^-1`` (the planned pose seen from the CMM).
    ``plan_targets``: the planned poses (plan order) the park point must clear
    (:mod:`.probe_path`). The CMM is prepared at once, before anything moves
    (:meth:`~.ipp.IppClient.prepare`: homed, or homed with ``home``; ``tool`` chosen
    or the active one queried): a machine that is not homed is refused here.

    Each PtMeas reports the ball's centre; the surface point is ``centre - ER * IJK``
    (:func:`~.probe_touch.surface_point`), and the journal keeps the centres, the radius and
    the tool beside the points (:meth:`take_journal_extras`). CMM errors, timeouts
    and a lost connection raise :class:`~.faults.CmmError` naming the pose, plane and
    point (the session pauses); the next pose reconnects when needed and, when the
    server holds an error, clears it only when the client's ``confirm_clear`` agrees.
    """

    def __init__(self, client, home_points, plan_targets, clearance=None, home=False,
                 tool=None, diagnostics=None):
        home_points.require_planes()
        if len(home_points.poses()) != 1:
            raise InputError(f"the touch points must be one home measurement, found poses "
                             f"{home_points.poses()}")
        missing = [p.label for p in home_points.planes if p.ijk is None]
        if missing:
            raise InputError(f"the touch points need probe vectors i,j,k (missing for "
                             f"{', '.join(missing)})", file=home_points.planes[0].source)
        planes = {p.label: p for p in home_points.planes}
        self.home_planes = [planes[name] for name in PLANE_NAMES]
        fits = [fit_plane(p.xyz, p.ijk) for p in self.home_planes]
        normals = np.array([f.normal for f in fits])
        corner = corner_of(normals, [f.point for f in fits])
        # mTp(home) = mTb: the planned poses bTp(k) are given in its axes
        self.mTp_home = next(iter(measured_frames(home_points,
                                                  diagnostics=diagnostics).values()))
        self._invert, self._pose = invert_transform, pose_to_matrix
        self.clearance = DEFAULT_CLEARANCE_MM if clearance is None else float(clearance)
        self.path = CornerPath(corner, normals, self.clearance,
                               [self._motion(t) for t in plan_targets])
        self.client = client
        self.home, self.tool = home, tool
        try:
            self.summary = client.prepare(home=home, tool=tool)
            self._check_radius(client.tool_radius)
        except InputError:
            client.close()
            raise
        self._extras = None

    def _motion(self, target):
        return self.mTp_home @ self._pose(np.asarray(target, dtype=float)) @ \
            self._invert(self.mTp_home)

    def _check_radius(self, radius):
        if radius is not None and not radius < self.clearance:
            raise InputError(f"the clearance ({self.clearance:g} mm) must exceed the probe's "
                             f"radius ({radius:g} mm)")

    def describe(self):
        return f"live CMM {self.client.name} ({self.summary}; clearance {self.clearance:g} mm)"

    def close(self):
        self.client.close()
        self.client.log.close()

    def take_journal_extras(self):
        """``{plane: {"centre", "radius", "tool"}}`` of the last acquire (once), for the
        journal beside the surface points."""
        extras, self._extras = self._extras, None
        return extras

    def _ready(self):
        """Reconnected and prepared after a drop; a held error cleared (when confirmed)."""
        client = self.client
        if not client.connected:
            client.prepare(home=self.home, tool=self.tool)
        elif client.held_error is not None:
            client.clear_errors()

    def _probing_lines(self, D):
        """(point, normal) of every PtMeas of the pose ``D``: the lines the probe goes
        down and up along."""
        for plane in self.home_planes:
            normal = self._normal(plane, D)
            for target in plane.xyz @ D[:3, :3].T + D[:3, 3]:
                yield target, normal

    @staticmethod
    def _normal(plane, D):
        normal = (plane.ijk @ D[:3, :3].T).mean(axis=0)
        return normal / np.linalg.norm(normal)

    def _leave(self, D):
        """From wherever the probe stands to the park point, by clear moves only: a
        probe left on one of this pose's probing lines (a PtMeas that failed or was cut
        off) backs out along it first."""
        client, path = self.client, self.path
        here = client.position()
        if np.linalg.norm(here - path.park) < 1e-3:
            return
        for point, normal in self._probing_lines(D):
            offset = here - point
            along = offset @ normal
            if np.linalg.norm(offset - along * normal) < 0.05 and along < self.clearance:
                client.log.note("the probe is on a probing line: back out along it")
                here = point + self.clearance * normal
                client.go_to(here)
                break
        if not path.segment_clear(here, path.park, D, margin=0.5 * self.clearance):
            raise CmmError(f"the probe stands at {np.round(here, 3).tolist()}, too near the "
                           f"part to leave it in a straight line: jog it clear (at least "
                           f"{self.clearance:g} mm above one of the planes), then resume",
                           file=client.name, kind="state")
        client.go_to(path.park)

    def acquire(self, planned, h_read):
        D = self._motion(planned.target)
        where = f"pose {planned.number}"
        out, extras = Measurements(), {}
        try:
            self._ready()
            self._leave(D)
            for plane in self.home_planes:
                targets = plane.xyz @ D[:3, :3].T + D[:3, 3]
                normal = self._normal(plane, D)
                above = self.path.plane_moves(targets, normal)
                self.path.check([self.path.park, *above, self.path.park], D,
                                f"{where}, plane {plane.label}")
                surface, ijk, centres, radii = [], [], [], []
                for index, (target, over) in enumerate(zip(targets, above)):
                    where = (f"pose {planned.number}, plane {plane.label}, point {index + 1} "
                             f"({', '.join(f'{v:.3f}' for v in target)})")
                    self.client.go_to(over)
                    touch = self.client.pt_meas(target, normal)
                    self._check_radius(touch.radius)
                    point, direction, radius = surface_point(touch, self.client.tool_radius,
                                                             normal)
                    surface.append(point)
                    ijk.append(direction)
                    centres.append(touch.centre.tolist())
                    radii.append(radius)
                self.client.go_to(above[-1])
                self.client.go_to(self.path.park)
                out.add(PlanePoints(planned.number, plane.label, surface, ijk,
                                    source=self.client.name))
                extras[plane.label] = {"centre": centres, "radius": radii,
                                       "tool": self.client.tool_name}
        except CmmError as exc:
            raise exc.with_context(where) from None
        except KeyboardInterrupt as interrupt:
            # Ctrl-C, SIGTERM or SIGHUP (core.errors.Interrupted) while the CMM may move
            interrupt.stop_sent = self.client.abort(f"{where}: "
                                                    f"{interrupt or 'interrupted by the user'}")
            raise
        self._extras = extras
        return out


class TwinSource:
    """The digital twin's CMM: points of the planes at the twin's TRUE pose for ``h_read``."""

    def __init__(self, twin):
        self.twin = twin

    def describe(self):
        return f"digital twin (seed {self.twin.seed})"

    def acquire(self, planned, h_read):
        return _renumber(self.twin.measure(np.atleast_2d(h_read)), planned.number)
