"""A live CMM over I++ DME as a session's point source: it touches the planes at every pose.

:class:`IppSource` has the ``acquire(planned, h_read)`` interface of the
sources of :mod:`.cmm`. The points to touch are those of a home measurement
(with their probe vectors); at pose k they are carried by
``mTp(home) . bTp(k) . inverse(mTp(home))``, the planned pose seen from the
CMM, and touched with ``PtMeas`` through an :class:`~.ipp.IppClient`, along
the clearance path of :mod:`.probe_path`. Coordinates in mm, in the CMM's
frame {m}.
"""

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import PLANE_NAMES, Measurements, PlanePoints
from ThreePlanesWorkbench.engine.measure.campaign_frames import measured_frames
from ThreePlanesWorkbench.engine.measure.planes import fit_plane
from ThreePlanesWorkbench.engine.measure.rotations import invert_transform, pose_to_matrix
from ThreePlanesWorkbench.motion.faults import CmmError
from ThreePlanesWorkbench.motion.probe_path import DEFAULT_CLEARANCE_MM, CornerPath, corner_of
from ThreePlanesWorkbench.motion.probe_touch import surface_point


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
