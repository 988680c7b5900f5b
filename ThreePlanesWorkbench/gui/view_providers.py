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
multiplied by the ``Exaggeration`` factor.
"""

import json

import FreeCAD
import numpy as np

from ThreePlanesWorkbench.gui import overlays, preferences
from ThreePlanesWorkbench.gui.commands import icon

ICONS = {"ThreePlanes::Planes": "ThreePlanes_Planes",
         "ThreePlanes::Session": "ThreePlanes_Session",
         "ThreePlanes::Measurement": "ThreePlanes_Measurement",
         "ThreePlanes::Result": "ThreePlanes_Result"}
PLANE_COLOURS = {"Alpha": (0.95, 0.75, 0.0), "Beta": (0.85, 0.2, 0.85), "Gamma": (0.0, 0.75, 0.8)}
PLANE_PREFIXES = ("Alpha", "Beta", "Gamma")
DISPLAY_MODE = "Overlay"
COMPARE_WITH = ["Nominal", "Latest result"]


def matrix(placement):
    """(4, 4) numpy transform of a FreeCAD Placement."""
    return np.array(placement.toMatrix().A, dtype=float).reshape(4, 4)


def _kind(obj):
    return getattr(getattr(obj, "Proxy", None), "Type", None)


def _find_kind(objects, kind):
    return [o for o in objects if _kind(o) == kind]


def _planes_of(obj):
    """The Planes object that defines the base frame for ``obj`` (or None)."""
    doc = obj.Document
    session = obj if _kind(obj) == "ThreePlanes::Session" else _session_of(obj)
    if session is not None and getattr(session, "Planes", None) is not None:
        return session.Planes
    found = _find_kind(doc.Objects, "ThreePlanes::Planes")
    return found[0] if found else None


def _session_of(obj):
    for parent in obj.InList:
        if _kind(parent) == "ThreePlanes::Session":
            return parent
    return None


def base_in_document(obj):
    """dTb (4, 4): the base frame in the document's frame (see module docstring)."""
    planes = _planes_of(obj)
    if planes is None or not hasattr(planes, "NominalFrame"):
        return np.eye(4)
    return matrix(planes.NominalFrame)


def attach(obj):
    """Give a ThreePlanes object its view provider (called by the document layer)."""
    providers = {"ThreePlanes::Planes": PlanesViewProvider,
                 "ThreePlanes::Session": SessionViewProvider,
                 "ThreePlanes::Measurement": MeasurementViewProvider,
                 "ThreePlanes::Result": ResultViewProvider}
    cls = providers.get(_kind(obj), ViewProvider)
    if obj.ViewObject is not None:
        cls(obj.ViewObject)


class ViewProvider:
    """Icon, redraw on change and persistence (nothing is kept across saves); no overlay."""

    def __init__(self, vobj):
        vobj.Proxy = self
        self.add_view_properties(vobj)

    def add_view_properties(self, vobj):
        pass

    def attach(self, vobj):
        self.Object = vobj.Object
        self.add_view_properties(vobj)

    def getIcon(self):  # noqa: N802
        return icon(ICONS.get(_kind(self.Object), "ThreePlanesWorkbench"))

    def updateData(self, obj, prop):  # noqa: N802
        if prop in self.watched:
            self.redraw()

    def onChanged(self, vobj, prop):  # noqa: N802
        if prop in ("TriadSize", "Exaggeration"):
            self.redraw()

    #: data properties whose change redraws the overlay
    watched = ()

    def redraw(self):
        """Rebuild the overlay from the object's properties."""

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
        from pivy import coin
        super().attach(vobj)
        self.root = coin.SoSeparator()
        self.root.setName("ThreePlanesOverlay")
        vobj.addDisplayMode(self.root, DISPLAY_MODE)
        self.redraw()

    def getDisplayModes(self, vobj):  # noqa: N802 - FreeCAD API
        return [DISPLAY_MODE]

    def getDefaultDisplayMode(self):  # noqa: N802
        return DISPLAY_MODE

    def setDisplayMode(self, mode):  # noqa: N802
        return mode


def _add_float(vobj, name, group, doc, default):
    if name not in vobj.PropertiesList:
        vobj.addProperty("App::PropertyFloat", name, group, doc)
        setattr(vobj, name, default)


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
        self.triad = self._add(overlays.Triad(matrix(obj.NominalFrame), size, "nominal {p}"))
        for prefix in PLANE_PREFIXES:
            point, normal = getattr(obj, f"{prefix}Point"), getattr(obj, f"{prefix}Normal")
            if normal.Length > 0:
                self._add(overlays.Arrow(tuple(point), tuple(normal), 0.6 * size,
                                         PLANE_COLOURS[prefix]))


    def doubleClicked(self, vobj):  # noqa: N802 - FreeCAD API
        import FreeCADGui
        if FreeCADGui.Control.activeDialog():
            return False
        from ThreePlanesWorkbench.gui.panel_planes import PickPlanesPanel
        FreeCADGui.Control.showDialog(PickPlanesPanel(vobj.Object.Document, vobj.Object))
        return True


class MeasurementViewProvider(OverlayViewProvider):
    """One measured pose: its probe points as markers and its measured frame, on the model."""

    watched = ("MeasuredFrame", "RelativePose", "HomeFrame",
               "AlphaPoints", "BetaPoints", "GammaPoints")

    def add_view_properties(self, vobj):
        _add_float(vobj, "TriadSize", "Overlay", "Axis length of the triad (mm)",
                   0.5 * preferences.get("TriadSize"))

    def redraw(self):
        root = self._clear()
        if root is None:
            return
        obj = self.Object
        dTb = base_in_document(obj)
        dTm = dTb @ np.linalg.inv(matrix(obj.HomeFrame))
        self.markers = {}
        for prefix in PLANE_PREFIXES:
            points = np.array([tuple(v) for v in getattr(obj, f"{prefix}Points")]).reshape(-1, 3)
            if len(points):
                shown = points @ dTm[:3, :3].T + dTm[:3, 3]
                self.markers[prefix] = self._add(overlays.Markers(
                    shown, PLANE_COLOURS[prefix], preferences.get("MarkerSize")))
        self.triad = self._add(overlays.Triad(dTb @ matrix(obj.RelativePose),
                                              obj.ViewObject.TriadSize, f"pose {obj.Pose}",
                                              line_width=2.0))


class SessionViewProvider(ViewProvider):
    """Predicted against measured frames of every pose, deviations exaggerated.

    The prediction is the forward kinematics of the nominal parameters, or of the
    latest Result's identified ones (view property ``CompareWith``): after a
    calibration the exaggerated deviations shrink.
    """

    watched = ("Group", "NominalJson", "Planes")

    def attach(self, vobj):
        # A group must not get a display mode of its own: FreeCAD then keeps its children
        # visible whatever their Visibility. The overlay hangs in the root node under a
        # switch that follows the session's Visibility (the tree's toggle) instead.
        from pivy import coin
        super().attach(vobj)
        self.root = coin.SoSeparator()
        self.root.setName("ThreePlanesOverlay")
        self.switch = coin.SoSwitch()
        self.switch.addChild(self.root)
        vobj.RootNode.addChild(self.switch)
        self._follow_visibility(vobj)
        self.redraw()

    def _follow_visibility(self, vobj):
        from pivy import coin
        self.switch.whichChild = coin.SO_SWITCH_ALL if vobj.Visibility else coin.SO_SWITCH_NONE

    def onChanged(self, vobj, prop):  # noqa: N802
        if prop == "Visibility" and hasattr(self, "switch"):
            self._follow_visibility(vobj)
        else:
            super().onChanged(vobj, prop)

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

    def onChanged(self, vobj, prop):  # noqa: N802
        if prop == "Visibility" and hasattr(self, "switch"):
            self._follow_visibility(vobj)
        elif prop == "CompareWith":
            self.redraw()
        else:
            super().onChanged(vobj, prop)

    def reference_parameters(self):
        """The RobotParameters the frames are compared with (see ``CompareWith``)."""
        from ThreePlanesWorkbench.engine.params import RobotParameters
        obj = self.Object
        if getattr(obj.ViewObject, "CompareWith", COMPARE_WITH[0]) == COMPARE_WITH[1]:
            results = _find_kind(obj.Group, "ThreePlanes::Result")
            if results and results[-1].ParametersJson:
                return RobotParameters.from_dict(json.loads(results[-1].ParametersJson),
                                                 validate=False)
        return RobotParameters.from_dict(json.loads(obj.NominalJson))

    def frames(self):
        """``[(pose, predicted dT, drawn dT)]`` for the session's measured poses (4, 4 each)."""
        from ThreePlanesWorkbench.engine.kinematics import forward_kinematics
        obj = self.Object
        measurements = sorted(_find_kind(obj.Group, "ThreePlanes::Measurement"),
                              key=lambda m: m.Pose)
        if not measurements or not obj.NominalJson:
            return []
        nominal = self.reference_parameters()
        h = np.array([list(m.MotorDisplacements) or [0.0] * 6 for m in measurements])
        predicted, info = forward_kinematics(nominal, h, full_output=True)
        dTb = base_in_document(obj)
        factor = obj.ViewObject.Exaggeration
        out = []
        for m, bTp_nominal, ok in zip(measurements, predicted, info["converged"]):
            if not ok:
                continue
            drawn = overlays.exaggerated(bTp_nominal, matrix(m.RelativePose), factor)
            out.append((m.Pose, dTb @ bTp_nominal, dTb @ drawn))
        return out

    def redraw(self):
        root = self._clear()
        if root is None:
            return
        size = self.Object.ViewObject.TriadSize
        self.triads = []
        try:
            frames = self.frames()
        except (ValueError, KeyError) as error:  # a nominal that does not parse, FK failing
            FreeCAD.Console.PrintWarning(f"{self.Object.Label}: frames not drawn: {error}\n")
            return
        for pose, nominal, drawn in frames:
            self._add(overlays.Triad(nominal, size, "", line_width=1.5, dashed=True))
            self.triads.append(self._add(overlays.Triad(drawn, size, f"{pose}", line_width=3.0)))


class ResultViewProvider(ViewProvider):
    """A calibration result: double-click shows its Table I, Table II and figures again."""

    def doubleClicked(self, vobj):  # noqa: N802 - FreeCAD API
        import FreeCADGui
        if FreeCADGui.Control.activeDialog():
            return False
        from ThreePlanesWorkbench.gui.panel_calibrate import ResultPanel
        FreeCADGui.Control.showDialog(ResultPanel(vobj.Object))
        return True
