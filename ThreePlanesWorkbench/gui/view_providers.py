"""View providers of the workbench's document objects: icons and Coin overlays.

The document layer calls :func:`attach` for each object it creates while a GUI
runs. Each overlay is the object's display mode, so the tree's visibility
toggle (Space) shows and hides it.

Frames on the model: the CAD model stands at home, where the base frame is the
platform frame (SPEC.md section 1), so the base frame in the document is the
Planes object's ``NominalFrame`` (dTb = dTp(home)); without a Planes object
{b} is the document's frame. A measured pose bTp(k) is drawn at dTb . bTp(k);
probe points, taken in the CMM frame {m}, are drawn through
dTm = dTb . inverse(mTp(home)).

A session draws, for every measured pose, the nominal frame (the pose the
nominal parameters predict for the pose's motor displacements, by the
engine's forward kinematics) and the measured one with its deviation
multiplied by the ``Exaggeration`` factor (``usecases/overlay_frames.py``
computes them and which poses are shown). All of them go into two
:class:`overlays.TriadSet` (eleven Coin nodes each, whatever the number of
poses); the pose numbers are written only when at most ``MaxLabels`` frames
are drawn. The view properties ``FirstPose``, ``LastPose``, ``EveryNth`` and
``OnlySelected`` choose which poses are drawn (a campaign of 1000 poses is a
hedgehog otherwise).

Redraws are deferred and coalesced: a change of a watched property marks the
overlay out of date and one redraw runs from the event loop. Importing N poses
changes the session's ``Group`` N times and each pose's properties several
times; redrawing at each change made the import quadratic (200 poses: 30 s,
``benchmarks/bench_overlays.py``). The drawings' readers (``triads``,
``markers``, ``triad``) bring them up to date first. A pose's own overlay
(points and frame) is built only while it is shown or read: the import
panels hide them, the session draws their frames.
"""

import weakref

import FreeCAD
import FreeCADGui
import numpy as np
from pivy import coin
from PySide import QtCore

from ThreePlanesWorkbench.document import kinds
from ThreePlanesWorkbench.document.conversions import matrix_from_placement
from ThreePlanesWorkbench.document.objects import PLANE_PROPERTY_PREFIX
from ThreePlanesWorkbench.document.robot_features import read_robot
from ThreePlanesWorkbench.document import session_contents
from ThreePlanesWorkbench.document.robot_object import robot_picks
from ThreePlanesWorkbench.gui import overlays, preferences, robot_drawing
from ThreePlanesWorkbench.gui.icons import icon
from ThreePlanesWorkbench.gui.panel_planes import PickPlanesPanel
from ThreePlanesWorkbench.gui.panel_robot_definition import DefineRobotPanel
from ThreePlanesWorkbench.usecases.overlay_frames import pose_filter, predicted_and_drawn

ICONS = {"ThreePlanes::Planes": "ThreePlanes_Planes",
         "ThreePlanes::Session": "ThreePlanes_Session",
         "ThreePlanes::Measurement": "ThreePlanes_Measurement",
         "ThreePlanes::Result": "ThreePlanes_Result",
         "ThreePlanes::Robot": "ThreePlanes_DefineRobot",
         "ThreePlanes::Verification": "ThreePlanes_Verification"}
PLANE_COLOURS = {"Alpha": (0.95, 0.75, 0.0), "Beta": (0.85, 0.2, 0.85), "Gamma": (0.0, 0.75, 0.8)}
DISPLAY_MODE = "Overlay"
COMPARE_WITH = ["Nominal", "Latest result"]
#: Delay of a deferred redraw while the document recomputes (ms).
RETRY_MS = 50


def _planes_of(obj):
    """The Planes object that defines the base frame for ``obj`` (or None)."""
    doc = obj.Document
    session = obj if kinds.kind_of(obj) == "ThreePlanes::Session" else _session_of(obj)
    if session is not None and getattr(session, "Planes", None) is not None:
        return session.Planes
    found = kinds.find(doc, "ThreePlanes::Planes")
    return found[0] if found else None


def _session_of(obj):
    for parent in obj.InList:
        if kinds.kind_of(parent) == "ThreePlanes::Session":
            return parent
    return None


def base_in_document(obj):
    """dTb (4, 4): the base frame in the document's frame (see module docstring)."""
    planes = _planes_of(obj)
    if planes is None or not hasattr(planes, "NominalFrame"):
        return np.eye(4)
    return matrix_from_placement(planes.NominalFrame)


def attach(obj):
    """Give a ThreePlanes object its view provider (called by the document layer)."""
    providers = {"ThreePlanes::Planes": PlanesViewProvider,
                 "ThreePlanes::Session": SessionViewProvider,
                 "ThreePlanes::Measurement": MeasurementViewProvider,
                 "ThreePlanes::Result": ResultViewProvider,
                 "ThreePlanes::Robot": RobotViewProvider}
    cls = providers.get(kinds.kind_of(obj), ViewProvider)
    if obj.ViewObject is not None:
        cls(obj.ViewObject)


class ViewProvider:
    """Icon, deferred redraw on change and persistence (nothing kept across saves); no overlay."""

    def __init__(self, vobj):
        vobj.Proxy = self
        self.add_view_properties(vobj)

    def add_view_properties(self, vobj):
        pass

    def attach(self, vobj):
        self.Object = vobj.Object
        self.add_view_properties(vobj)

    def getIcon(self):
        return icon(ICONS.get(kinds.kind_of(self.Object), "ThreePlanesWorkbench"))

    def updateData(self, obj, prop):
        if prop in self.watched:
            self.request_redraw()

    def onChanged(self, vobj, prop):
        if prop in ("TriadSize", "Exaggeration"):
            self.request_redraw()

    #: data properties whose change redraws the overlay
    watched = ()

    def redraw(self):
        """Rebuild the overlay from the object's properties, now."""

    # -- deferred redraws (module docstring) ------------------------------------------
    def request_redraw(self):
        """Mark the overlay out of date; one redraw follows from the event loop."""
        self._pending = True
        if not getattr(self, "_scheduled", False):
            self._scheduled = True
            QtCore.QTimer.singleShot(0, self._deferred)

    def _deferred(self):
        self._scheduled = False
        if not self._alive():
            return
        if self.Object.Document.Recomputing:
            # The recompute's progress bar runs the event loop mid-import, before the
            # importer has hidden the new poses: draw once the document has settled.
            self._scheduled = True
            QtCore.QTimer.singleShot(RETRY_MS, self._deferred)
        elif self.draw_when_idle():
            self.refresh()

    def draw_when_idle(self):
        """Whether a requested redraw runs from the event loop (else when read or shown)."""
        return True

    def refresh(self):
        """Redraw now if a redraw is pending (and the object still exists)."""
        if getattr(self, "_pending", False) and getattr(self, "root", None) is not None \
                and self._alive():
            self._pending = False
            self.redraw()

    def _alive(self):
        try:
            return self.Object.ViewObject is not None
        except (ReferenceError, AttributeError, RuntimeError):
            # deleted (RuntimeError: removed from its document, e.g. by an import that
            # replaces the poses, while a redraw was scheduled), or the document closed
            return False

    def _clear(self):
        root = getattr(self, "root", None)
        if root is not None:
            root.removeAllChildren()
        return root

    def _add(self, drawing):
        self.root.addChild(drawing.node)
        return drawing

    def __getstate__(self):
        return None

    def __setstate__(self, state):
        return None

    def dumps(self):
        return None

    def loads(self, state):
        return None


class OverlayViewProvider(ViewProvider):
    """A view provider whose overlay is its one display mode (not for groups)."""

    def attach(self, vobj):
        super().attach(vobj)
        self.root = coin.SoSeparator()
        self.root.setName("ThreePlanesOverlay")
        vobj.addDisplayMode(self.root, DISPLAY_MODE)
        self.request_redraw()

    def getDisplayModes(self, vobj):  # FreeCAD API
        return [DISPLAY_MODE]

    def getDefaultDisplayMode(self):
        return DISPLAY_MODE

    def setDisplayMode(self, mode):
        return mode


def _add_property(vobj, kind, name, group, doc, default):
    if name not in vobj.PropertiesList:
        vobj.addProperty(kind, name, group, doc)
        setattr(vobj, name, default)


def _add_float(vobj, name, group, doc, default):
    _add_property(vobj, "App::PropertyFloat", name, group, doc, default)


class _SelectionFollower:
    """Redraws the sessions that draw only the selected poses when the selection changes.

    Registered once with ``FreeCADGui.Selection``; holds the view providers weakly.
    """

    def __init__(self):
        self.providers = weakref.WeakSet()
        self.registered = False

    def follow(self, provider, on):
        if on:
            if not self.registered:
                FreeCADGui.Selection.addObserver(self)
                self.registered = True
            self.providers.add(provider)
        else:
            self.providers.discard(provider)

    def _changed(self, *args):
        for provider in list(self.providers):
            provider.request_redraw(frames_changed=False)

    # FreeCAD's observer interface (addSelection(doc, obj, sub, pnt), clearSelection(doc), ...)
    addSelection = removeSelection = setSelection = clearSelection = _changed


SELECTION = _SelectionFollower()


class PlanesViewProvider(OverlayViewProvider):
    """The nominal platform frame and the three faces' outward normals on the model."""

    watched = ("NominalFrame",)

    def add_view_properties(self, vobj):
        _add_float(vobj, "TriadSize", "Overlay", "Axis length of the triads (mm)",
                   preferences.get("TriadSize"))

    def redraw(self):
        root = self._clear()
        if root is None:
            return
        obj, size = self.Object, self.Object.ViewObject.TriadSize
        self._triad = self._add(overlays.Triad(matrix_from_placement(obj.NominalFrame), size,
                                               "nominal platform frame",
                                               scene=obj.Document.Name))
        for prefix in PLANE_PROPERTY_PREFIX.values():
            point, normal = getattr(obj, f"{prefix}Point"), getattr(obj, f"{prefix}Normal")
            if normal.Length > 0:
                self._add(overlays.Arrow(tuple(point), tuple(normal), 0.6 * size,
                                         PLANE_COLOURS[prefix]))

    @property
    def triad(self):
        """The nominal platform frame's :class:`overlays.Triad` (drawn up to date)."""
        self.refresh()
        return self._triad

    def doubleClicked(self, vobj):  # FreeCAD API
        if FreeCADGui.Control.activeDialog():
            return False
        FreeCADGui.Control.showDialog(PickPlanesPanel(vobj.Object.Document, vobj.Object))
        return True


class RobotViewProvider(OverlayViewProvider):
    """The Robot's six links on the model (joints, links, track arrows over the strokes);
    double-click to edit them in the Define the robot panel."""

    watched = ("NominalJson", "Problems")

    def redraw(self):
        root = self._clear()
        if root is None:
            return
        obj = self.Object
        reading = read_robot(obj.Planes, robot_picks(obj))
        failing = {p.link for p in reading.definition.errors}
        sketches = [robot_drawing.sketch_of(i, g, "incomplete" if g is None else
                                            ("error" if i in failing else "ok"))
                    for i, g in enumerate(reading.geometry, start=1)]
        self._drawing = self._add(robot_drawing.RobotDrawing())
        self._drawing.set_links(sketches)

    def doubleClicked(self, vobj):  # FreeCAD API
        if FreeCADGui.Control.activeDialog():
            return False
        FreeCADGui.Control.showDialog(DefineRobotPanel(vobj.Object.Document, vobj.Object))
        return True


class MeasurementViewProvider(OverlayViewProvider):
    """One measured pose: its probe points as markers and its measured frame, on the model."""

    watched = ("MeasuredFrame", "RelativePose", "HomeFrame",
               "AlphaPoints", "BetaPoints", "GammaPoints")

    def add_view_properties(self, vobj):
        _add_float(vobj, "TriadSize", "Overlay", "Axis length of the triad (mm)",
                   0.5 * preferences.get("TriadSize"))

    def draw_when_idle(self):
        # Hidden (as imported poses start): built when shown or read, not for nothing.
        return bool(self.Object.ViewObject.Visibility)

    def onChanged(self, vobj, prop):
        if prop == "Visibility" and vobj.Visibility:
            self.refresh()
        else:
            super().onChanged(vobj, prop)

    def redraw(self):
        root = self._clear()
        if root is None:
            return
        obj = self.Object
        dTb = base_in_document(obj)
        dTm = dTb @ np.linalg.inv(matrix_from_placement(obj.HomeFrame))
        self._markers = {}
        for prefix in PLANE_PROPERTY_PREFIX.values():
            points = np.array([tuple(v) for v in getattr(obj, f"{prefix}Points")]).reshape(-1, 3)
            if len(points):
                shown = points @ dTm[:3, :3].T + dTm[:3, 3]
                self._markers[prefix] = self._add(overlays.Markers(
                    shown, PLANE_COLOURS[prefix], preferences.get("MarkerSize")))
        self._triad = self._add(overlays.Triad(dTb @ matrix_from_placement(obj.RelativePose),
                                               obj.ViewObject.TriadSize, f"pose {obj.Pose}",
                                               line_width=2.0, scene=obj.Document.Name))

    @property
    def markers(self):
        """``{"Alpha": overlays.Markers, ...}`` of the planes with points (drawn up to date)."""
        self.refresh()
        return self._markers

    @property
    def triad(self):
        """The measured frame's :class:`overlays.Triad` (drawn up to date)."""
        self.refresh()
        return self._triad


class SessionViewProvider(ViewProvider):
    """Predicted against measured frames of the poses, deviations exaggerated.

    The prediction is the forward kinematics of the nominal parameters, or of the
    latest Result's identified ones (view property ``CompareWith``): after a
    calibration the exaggerated deviations shrink. ``FirstPose``/``LastPose``,
    ``EveryNth`` and ``OnlySelected`` choose the poses drawn; ``MaxLabels`` how
    many may carry their pose number.
    """

    watched = ("Group", "NominalJson", "Planes")
    #: view properties that change which frames are drawn, not the frames themselves
    shown_properties = ("FirstPose", "LastPose", "EveryNth", "OnlySelected", "MaxLabels",
                        "TriadSize")

    def attach(self, vobj):
        # A group must not get a display mode of its own: FreeCAD then keeps its children
        # visible whatever their Visibility. The overlay hangs in the root node under a
        # switch that follows the session's Visibility (the tree's toggle) instead.
        self._frames = None
        super().attach(vobj)
        self.root = coin.SoSeparator()
        self.root.setName("ThreePlanesOverlay")
        self.switch = coin.SoSwitch()
        self.switch.addChild(self.root)
        vobj.RootNode.addChild(self.switch)
        self._follow_visibility(vobj)
        SELECTION.follow(self, vobj.OnlySelected)
        self.request_redraw()

    def _follow_visibility(self, vobj):
        self.switch.whichChild = coin.SO_SWITCH_ALL if vobj.Visibility else coin.SO_SWITCH_NONE

    def add_view_properties(self, vobj):
        _add_float(vobj, "TriadSize", "Overlay", "Axis length of the triads (mm)",
                   preferences.get("TriadSize"))
        _add_float(vobj, "Exaggeration", "Overlay",
                   "Measured frames are drawn at predicted + factor x deviation",
                   preferences.get("Exaggeration"))
        if "CompareWith" not in vobj.PropertiesList:
            vobj.addProperty("App::PropertyEnumeration", "CompareWith", "Overlay",
                             "Model whose predicted poses the measured frames are drawn "
                             "against: the nominal parameters or the latest calibration")
            vobj.CompareWith = COMPARE_WITH
            vobj.CompareWith = COMPARE_WITH[0]
        _add_property(vobj, "App::PropertyInteger", "FirstPose", "Poses shown",
                      "Lowest pose number whose frames are drawn", 0)
        _add_property(vobj, "App::PropertyInteger", "LastPose", "Poses shown",
                      "Highest pose number whose frames are drawn; -1: up to the last", -1)
        _add_property(vobj, "App::PropertyIntegerConstraint", "EveryNth", "Poses shown",
                      "Draw every Nth pose of the range (1: all), from the first",
                      (1, 1, 1000000, 1))
        _add_property(vobj, "App::PropertyBool", "OnlySelected", "Poses shown",
                      "Draw only the poses selected in the tree or the 3D view "
                      "(none while none is selected)", False)
        _add_property(vobj, "App::PropertyInteger", "MaxLabels", "Poses shown",
                      "Write the pose numbers only when at most this many frames are drawn",
                      overlays.MAX_LABELS)

    def onChanged(self, vobj, prop):
        if prop == "Visibility" and hasattr(self, "switch"):
            self._follow_visibility(vobj)
        elif prop in ("CompareWith", "Exaggeration"):
            self.request_redraw()
        elif prop in self.shown_properties:
            if prop == "OnlySelected" and hasattr(self, "switch"):
                SELECTION.follow(self, vobj.OnlySelected)
            self.request_redraw(frames_changed=False)

    def request_redraw(self, frames_changed=True):
        """Redraw from the event loop; ``frames_changed`` False keeps the computed frames."""
        if frames_changed:
            self._frames = None
        super().request_redraw()

    def reference_parameters(self):
        """The RobotParameters the frames are compared with (see ``CompareWith``)."""
        obj = self.Object
        if getattr(obj.ViewObject, "CompareWith", COMPARE_WITH[0]) == COMPARE_WITH[1]:
            results = kinds.children(obj, "ThreePlanes::Result")
            if results and results[-1].ParametersJson:
                return session_contents.result_parameters(results[-1])
        return session_contents.session_nominal(obj)

    def frames(self):
        """``[(pose, predicted dT, drawn dT)]`` for all the session's measured poses (4, 4 each)."""
        obj = self.Object
        measurements = sorted(kinds.children(obj, "ThreePlanes::Measurement"),
                              key=lambda m: m.Pose)
        if not measurements or not obj.NominalJson:
            return []
        nominal = self.reference_parameters()
        h = np.array([list(m.MotorDisplacements) or [0.0] * 6 for m in measurements])
        measured = [matrix_from_placement(m.RelativePose) for m in measurements]
        dTb = base_in_document(obj)
        return [(measurements[k].Pose, dTb @ predicted, dTb @ drawn)
                for k, predicted, drawn in predicted_and_drawn(nominal, h, measured,
                                                               obj.ViewObject.Exaggeration)]

    def selected_poses(self):
        """Pose numbers of this session's Measurements selected in the GUI."""
        obj = self.Object
        mine = {m.Name for m in obj.Group}
        return {o.Pose for o in FreeCADGui.Selection.getSelection(obj.Document.Name)
                if o.Name in mine and kinds.kind_of(o) == "ThreePlanes::Measurement"}

    def shown_frames(self):
        """The computed frames that the ``Poses shown`` view properties keep."""
        vobj = self.Object.ViewObject
        frames = self._frames or []
        selected = self.selected_poses() if vobj.OnlySelected else None
        keep = pose_filter([pose for pose, _, _ in frames], vobj.FirstPose, vobj.LastPose,
                           vobj.EveryNth, selected)
        return [f for f, k in zip(frames, keep) if k]

    def redraw(self):
        """Compute every pose's frames again, then draw those shown."""
        try:
            self._frames = self.frames()
        except (ValueError, KeyError) as error:  # a nominal that does not parse, FK failing
            FreeCAD.Console.PrintWarning(f"{self.Object.Label}: frames not drawn: {error}\n")
            self._frames = []
        self._draw_shown()

    def refresh(self):
        if getattr(self, "_pending", False) and self._frames is not None and self._alive():
            self._pending = False
            self._draw_shown()  # only the choice of poses or the drawing changed
        else:
            super().refresh()

    def _draw_shown(self):
        root = self._clear()
        if root is None:
            return
        vobj = self.Object.ViewObject
        shown = self.shown_frames()
        transforms = np.array([f[1:] for f in shown]).reshape(-1, 2, 4, 4)
        scene = self.Object.Document.Name
        self._nominal_triads = self._add(overlays.TriadSet(
            transforms[:, 0], vobj.TriadSize, line_width=1.5, dashed=True, scene=scene))
        self._triads = self._add(overlays.TriadSet(
            transforms[:, 1], vobj.TriadSize, [str(pose) for pose, _, _ in shown],
            max_labels=vobj.MaxLabels, line_width=3.0, scene=scene))
        self._legend = self._add(overlays.Legend(legend_lines(vobj.Exaggeration,
                                                              vobj.CompareWith)))

    @property
    def triads(self):
        """:class:`overlays.TriadSet` of the measured (exaggerated) frames drawn, up to date."""
        self.refresh()
        return self._triads

    @property
    def nominal_triads(self):
        """:class:`overlays.TriadSet` of the predicted frames drawn (dashed), up to date."""
        self.refresh()
        return self._nominal_triads


def legend_lines(exaggeration, compare_with):
    """The legend of a session's overlay: ``(text, colour)`` per line.

    Its words are in the overlays' text colour (the triads' own colours name the axes).
    """
    text = overlays.LABEL_COLOUR
    predicted = "nominal" if compare_with == "Nominal" else "latest result"
    return [("ThreePlanes session overlay", text),
            (f"solid triads: measured frames, deviation x{exaggeration:g}", text),
            (f"dashed triads: predicted by the {predicted}", text),
            ("X red, Y green, Z blue; numbers: poses", text),
            ("points on alpha", PLANE_COLOURS["Alpha"]),
            ("points on beta", PLANE_COLOURS["Beta"]),
            ("points on gamma", PLANE_COLOURS["Gamma"])]


class ResultViewProvider(ViewProvider):
    """A calibration result: double-click opens its results view (a document tab, as a
    spreadsheet's double-click does)."""

    def doubleClicked(self, vobj):  # FreeCAD API
        # Late on purpose: the view brings matplotlib (a second to load).
        from ThreePlanesWorkbench.gui.results_tabs import show_result
        show_result(vobj.Object)
        return True
