"""Proxies of the workbench's document objects (FreeCAD, no GUI).

Every object is a Python feature whose proxy ``Type`` is ``ThreePlanes::<Kind>``
(SPEC.md section 4). Proxies hold no data of their own: everything lives in
properties, so a FreeCAD without the workbench still opens the file and reads
the values (the proxy is then missing, the properties are not). The objects
are created by the make-functions (``document/make_<kind>.py``, :mod:`.changes`).

Kinds and their properties (lengths in mm, angles in degrees, frames named
as in the SPEC; the document's own coordinates are written {d}):

``ThreePlanes::Planes`` (App::FeaturePython), the three planes on the CAD model
    ``Alpha``, ``Beta``, ``Gamma``: links to planar faces of the end-effector's
    solid. Outputs, recomputed whenever the model changes:
    ``AlphaPoint/AlphaNormal`` (and beta, gamma): a point of the face and its
    outward unit normal in {d}; ``NominalFrame``: the platform frame {p} the
    faces define, in {d} (dTp, paper eqn 5); ``AngleAlphaBeta``,
    ``AngleAlphaGamma``, ``AngleBetaGamma``: angles between the planes;
    ``OutOfPlane``: gamma's normal out of the plane of the other two normals;
    ``Condition``: condition number of the matrix of the normals (1 for an
    orthogonal corner).

``ThreePlanes::Session`` (App::DocumentObjectGroupPython), a calibration
    ``Planes``: the Planes object; ``NominalJson``: the nominal parameters
    (SPEC JSON) and ``NominalSource`` where they came from; ``Robot``: the
    ``ThreePlanes::Robot`` they were taken from, if any (see
    :mod:`.robot_object`); measurement
    settings ``PlaneMap`` (``alpha=LABEL,...``), ``ProbeRadius``,
    ``Compensated``, ``Method`` (identification method); ``Group``: its
    Measurement and Result objects.

``ThreePlanes::Measurement`` (App::FeaturePython), one pose
    ``Pose``, ``MotorDisplacements`` (6, mm), ``IsHome``; probe points in the
    CMM frame {m}: ``AlphaPoints``, ``AlphaVectors`` (probe vectors i,j,k,
    empty when unknown), ``AlphaFeature`` (a plane the CMM fitted, point +
    normal, when there are no points), the same for beta and gamma;
    ``Source``, ``Compensated``, ``ProbeRadius``. Outputs, refitted on
    recompute: ``AlphaFitPoint``, ``AlphaFitNormal``, ``AlphaFlatness``,
    ``AlphaRms`` (and beta, gamma); ``MeasuredFrame`` (mTp); ``HomeFrame``
    (the mean home mTp of its session, set when imported); ``RelativePose``
    (bTp = inverse(HomeFrame) . MeasuredFrame, paper eqn 6) and
    ``PoseVector`` (x, y, z, phi, theta, psi of bTp).

``ThreePlanes::Result`` (App::DocumentObjectGroupPython), a calibration's outcome
    ``ParametersJson``: the identified parameters in the SPEC schema (plus
    ``method``, ``std``, ``statistics``, ``identifiability``, ``outliers``);
    ``NominalJson``; ``Method``; ``StandardDeviations`` (60) with
    ``ParameterLabels``; ``Rank``, ``Unknowns``, ``Condition`` and
    ``IdentifiabilityJson``; ``StatisticsJson``,
    ``OutliersJson``; ``PosesUsed``; ``PoseErrorsJson`` (per-pose errors
    before and after, um and arc-minutes), ``PoseErrorsKind``
    (``verification`` or ``calibration poses``), ``RmsBefore``,
    ``RmsAfter``; ``TableI``, ``TableII``: its spreadsheets (paper's
    Tables I and II), which are also its ``Group``.

The ``...Json`` properties are stores for programs: hidden from the property
editor, each shown in words by a read-only summary its proxy keeps up to date
(``_Proxy.summaries``): ``NominalParameters`` (a session's or Robot's
``NominalJson``), ``IdentifiedParameters``, ``Residuals`` and ``LeftOutPoints``
(a Result's ``ParametersJson``, ``StatisticsJson``, ``OutliersJson``).
"""

import FreeCAD
import numpy as np

from ThreePlanesWorkbench.document import geometry, view_hook
from ThreePlanesWorkbench.document.conversions import (matrix_from_placement,
                                                       placement_from_matrix, vector)
from ThreePlanesWorkbench.document.measurement_points import fit_measurement
from ThreePlanesWorkbench.document.summaries import (outlier_lines, parameter_lines,
                                                     statistics_lines)
from ThreePlanesWorkbench.engine.calibrate.calibration import METHODS  # a session's choices
from ThreePlanesWorkbench.engine.measure.rotations import invert_transform, matrix_to_pose

PLANE_PROPERTY_PREFIX = {"alpha": "Alpha", "beta": "Beta", "gamma": "Gamma"}


def _add(obj, type_name, name, group, doc, read_only=False, hidden=False):
    """Add a property unless it exists (objects saved by an older version get it on restore).

    ``hidden``: not in the property editor (the JSON stores: their readable summaries
    are shown instead, and nobody edits JSON by hand)."""
    if name not in obj.PropertiesList:
        obj.addProperty(type_name, name, group, doc)
    if hidden:
        obj.setEditorMode(name, ["ReadOnly", "Hidden"])
    elif read_only:
        obj.setEditorMode(name, 1)


class _Proxy:
    """Common proxy: the type string, persistence and property set-up."""

    Type = "ThreePlanes::Object"
    #: Version of the property layout, kept in the file.
    Version = 1

    #: Readable summaries of hidden JSON stores: ``{json property: (summary property,
    #: function of the JSON text giving the summary's lines)}``, kept up to date.
    summaries = {}

    def __init__(self, obj):
        obj.Proxy = self
        self.Type = type(self).Type
        self.add_properties(obj)
        self.update_summaries(obj)

    def onChanged(self, obj, prop):  # FreeCAD's name
        if prop in self.summaries and "Restore" not in obj.State:
            self.update_summaries(obj, [prop])

    def update_summaries(self, obj, stores=None):
        """Set the summaries of ``stores`` (all by default) from their JSON, where changed."""
        for store in stores or self.summaries:
            summary, lines = self.summaries[store]
            if store in obj.PropertiesList and summary in obj.PropertiesList:
                text = lines(getattr(obj, store))
                if list(getattr(obj, summary)) != text:
                    setattr(obj, summary, text)

    def onDocumentRestored(self, obj):
        self.add_properties(obj)
        self.update_summaries(obj)  # a document saved before the summaries existed
        # A document saved without a GUI (freecadcmd, make demo) has no view-provider
        # proxies to restore: give the objects theirs when a GUI opens it.
        view = getattr(obj, "ViewObject", None)
        if FreeCAD.GuiUp and view is not None and not hasattr(view.Proxy, "__dict__"):
            view_hook.attach(obj)

    # FreeCAD 0.20 persists proxies through __getstate__/__setstate__; later
    # versions call dumps/loads. The state is the type only: data is in properties.
    def __getstate__(self):
        return {"Type": self.Type, "Version": self.Version}

    def __setstate__(self, state):
        if isinstance(state, dict):
            self.Type = state.get("Type", type(self).Type)
        return None

    def dumps(self):
        return self.__getstate__()

    def loads(self, state):
        return self.__setstate__(state)


class PlanesProxy(_Proxy):
    """The three planes alpha, beta, gamma picked on the end-effector's solid."""

    Type = "ThreePlanes::Planes"

    def add_properties(self, obj):
        for name in PLANE_PROPERTY_PREFIX.values():
            _add(obj, "App::PropertyLinkSubGlobal", name, "Faces",
                 f"Planar face of the end-effector's solid that is the plane {name.lower()}")
        _add(obj, "App::PropertyLinkListGlobal", "Containers", "Faces",
             "Containers (App::Part) placing the faces' solids: moving them recomputes the "
             "frame")
        obj.setEditorMode("Containers", 2)
        for name in PLANE_PROPERTY_PREFIX.values():
            _add(obj, "App::PropertyVector", f"{name}Point", "Nominal planes",
                 f"A point of {name.lower()} in the document frame (mm)", read_only=True)
            _add(obj, "App::PropertyVector", f"{name}Normal", "Nominal planes",
                 f"Outward unit normal of {name.lower()} (away from the material)",
                 read_only=True)
        _add(obj, "App::PropertyPlacement", "NominalFrame", "Nominal frame",
             "Platform frame {p} of the three faces in the document frame (paper eqn 5)",
             read_only=True)
        for name, doc in (("AngleAlphaBeta", "alpha and beta"), ("AngleAlphaGamma",
                          "alpha and gamma"), ("AngleBetaGamma", "beta and gamma")):
            _add(obj, "App::PropertyAngle", name, "Nominal frame",
                 f"Angle between the planes {doc}", read_only=True)
        _add(obj, "App::PropertyAngle", "OutOfPlane", "Nominal frame",
             "Angle of gamma's normal out of the plane of alpha's and beta's normals",
             read_only=True)
        _add(obj, "App::PropertyFloat", "Condition", "Nominal frame",
             "Condition number of the normals' matrix (1 = orthogonal corner; the origin's "
             "error is up to this many times the planes' errors)", read_only=True)

    def execute(self, obj):
        planes = geometry.planes_of(obj)
        T, geo = geometry.nominal_frame(planes)
        for name, (point, normal) in zip(PLANE_PROPERTY_PREFIX.values(), planes):
            setattr(obj, f"{name}Point", vector(point))
            setattr(obj, f"{name}Normal", vector(normal))
        obj.NominalFrame = placement_from_matrix(T)
        obj.AngleAlphaBeta = float(geo["angle_ab"])
        obj.AngleAlphaGamma = float(geo["angle_ag"])
        obj.AngleBetaGamma = float(geo["angle_bg"])
        obj.OutOfPlane = float(geo["out_of_plane"])
        obj.Condition = float(geo["condition"])


class SessionProxy(_Proxy):
    """A calibration session: nominal parameters, settings and its measurements."""

    Type = "ThreePlanes::Session"
    summaries = {"NominalJson": ("NominalParameters", parameter_lines)}

    def add_properties(self, obj):
        _add(obj, "App::PropertyLink", "Planes", "Session",
             "The three planes (ThreePlanes::Planes) that define the platform frame")
        _add(obj, "App::PropertyString", "NominalJson", "Nominal",
             "Nominal robot parameters, SPEC JSON (threeplanes/robot-parameters@1)",
             hidden=True)
        _add(obj, "App::PropertyStringList", "NominalParameters", "Nominal",
             "The nominal parameters per link: P, B (mm), u, l (mm)", read_only=True)
        _add(obj, "App::PropertyString", "NominalSource", "Nominal",
             "Where the nominal parameters came from (file, CAD model, embedded default)")
        _add(obj, "App::PropertyLink", "Robot", "Nominal",
             "The Robot (ThreePlanes::Robot) the nominal comes from, if any: each "
             "calibration takes its current nominal")
        _add(obj, "App::PropertyString", "PlaneMap", "Measurement settings",
             "CMM feature labels of the planes: alpha=LABEL,beta=LABEL,gamma=LABEL "
             "(empty: the labels are alpha, beta, gamma)")
        _add(obj, "App::PropertyLength", "ProbeRadius", "Measurement settings",
             "Probe ball radius (used for uncompensated points)")
        _add(obj, "App::PropertyBool", "Compensated", "Measurement settings",
             "Points are probe-compensated surface points (else ball centres)")
        if "Method" not in obj.PropertiesList:
            obj.addProperty("App::PropertyEnumeration", "Method", "Measurement settings",
                            "Identification method: full (most accurate) or seed (the paper's)")
            obj.Method = list(METHODS)


class MeasurementProxy(_Proxy):
    """One measured pose: motor displacements, probe points, fitted planes and frame."""

    Type = "ThreePlanes::Measurement"

    def add_properties(self, obj):
        _add(obj, "App::PropertyInteger", "Pose", "Measurement", "Pose number (0 = home)")
        _add(obj, "App::PropertyFloatList", "MotorDisplacements", "Measurement",
             "Motor displacements h1..h6 from home (mm)")
        _add(obj, "App::PropertyBool", "IsHome", "Measurement",
             "A home measurement: pose 0 or all displacements zero", read_only=True)
        _add(obj, "App::PropertyString", "Source", "Measurement", "File the points came from")
        _add(obj, "App::PropertyBool", "Compensated", "Measurement",
             "Points are probe-compensated surface points (else ball centres)")
        _add(obj, "App::PropertyLength", "ProbeRadius", "Measurement", "Probe ball radius")
        for name in PLANE_PROPERTY_PREFIX.values():
            _add(obj, "App::PropertyVectorList", f"{name}Points", "Probe points",
                 f"Probe points of {name.lower()} in the CMM frame (mm)")
            _add(obj, "App::PropertyVectorList", f"{name}Vectors", "Probe points",
                 f"Probe vectors (outward normals) of the points of {name.lower()}, or empty")
            _add(obj, "App::PropertyFloatList", f"{name}Feature", "Probe points",
                 f"A plane the CMM fitted for {name.lower()} (x, y, z, i, j, k), used when "
                 f"there are no points; else empty")
            _add(obj, "App::PropertyVector", f"{name}FitPoint", "Fitted planes",
                 f"Point of the fitted plane {name.lower()} in the CMM frame (mm)",
                 read_only=True)
            _add(obj, "App::PropertyVector", f"{name}FitNormal", "Fitted planes",
                 f"Outward unit normal of the fitted plane {name.lower()}", read_only=True)
            _add(obj, "App::PropertyFloat", f"{name}Flatness", "Fitted planes",
                 f"Least-squares flatness of {name.lower()} (max - min residual, mm; -1 "
                 f"when unknown: a plane given as a fitted feature)",
                 read_only=True)
            _add(obj, "App::PropertyFloat", f"{name}Rms", "Fitted planes",
                 f"RMS residual of {name.lower()} (mm; -1 when unknown)", read_only=True)
        _add(obj, "App::PropertyPlacement", "MeasuredFrame", "Frame",
             "Platform frame in the CMM frame, mTp (paper eqn 5)", read_only=True)
        _add(obj, "App::PropertyPlacement", "HomeFrame", "Frame",
             "Mean home platform frame of the session, mTp(home), set on import")
        _add(obj, "App::PropertyPlacement", "RelativePose", "Frame",
             "bTp = inverse(HomeFrame) . MeasuredFrame (paper eqn 6)", read_only=True)
        _add(obj, "App::PropertyFloatList", "PoseVector", "Frame",
             "x, y, z (mm), phi, theta, psi (deg) of bTp; R = Rz(phi) Ry(theta) Rx(psi)",
             read_only=True)

    def execute(self, obj):
        fits, mTp = fit_measurement(obj)
        for name, fit in fits.items():
            prefix = PLANE_PROPERTY_PREFIX[name]
            setattr(obj, f"{prefix}FitPoint", vector(fit.point))
            setattr(obj, f"{prefix}FitNormal", vector(fit.normal))
            setattr(obj, f"{prefix}Flatness", _finite_or(fit.flatness, -1.0))
            setattr(obj, f"{prefix}Rms", _finite_or(fit.rms, -1.0))
        obj.IsHome = obj.Pose == 0 or not any(obj.MotorDisplacements)
        obj.MeasuredFrame = placement_from_matrix(mTp)
        bTp = invert_transform(matrix_from_placement(obj.HomeFrame)) @ mTp
        obj.RelativePose = placement_from_matrix(bTp)
        obj.PoseVector = [float(v) for v in matrix_to_pose(bTp)]


def _finite_or(value, fallback):
    """A float for a property; ``fallback`` (documented as "unknown") for NaN."""
    value = float(value)
    return value if np.isfinite(value) else fallback


class ResultProxy(_Proxy):
    """The outcome of a calibration (filled once by ``make_result.make_result``)."""

    Type = "ThreePlanes::Result"
    summaries = {"ParametersJson": ("IdentifiedParameters", parameter_lines),
                 "StatisticsJson": ("Residuals", statistics_lines),
                 "OutliersJson": ("LeftOutPoints", outlier_lines)}

    def add_properties(self, obj):
        _add(obj, "App::PropertyString", "ParametersJson", "Result",
             "Identified parameters, SPEC JSON (threeplanes/robot-parameters@1) with method, "
             "std, statistics, identifiability and outliers", hidden=True)
        _add(obj, "App::PropertyStringList", "IdentifiedParameters", "Result",
             "The identified parameters per link: P, B (mm), u, l (mm); Table I compares "
             "them with the nominal", read_only=True)
        _add(obj, "App::PropertyString", "NominalJson", "Result",
             "The nominal parameters the calibration started from (SPEC JSON)", hidden=True)
        _add(obj, "App::PropertyString", "Method", "Result", "Identification method",
             read_only=True)
        _add(obj, "App::PropertyFloatList", "StandardDeviations", "Result",
             "Standard deviations of the 60 parameters (mm; u unitless), order of "
             "ParameterLabels; NaN where unknown", read_only=True)
        _add(obj, "App::PropertyStringList", "ParameterLabels", "Result",
             "Names of the 60 parameters ('link 1 Px' ... 'link 6 l')", read_only=True)
        _add(obj, "App::PropertyIntegerList", "PosesUsed", "Result",
             "Pose numbers used by the identification", read_only=True)
        _add(obj, "App::PropertyStringList", "Warnings", "Result",
             "What the calibration warned of (left-out points, motor scale errors, "
             "undetermined combinations...), one per item", read_only=True)
        _add(obj, "App::PropertyString", "IdentifiabilityJson", "Identifiability",
             "Rank and condition figures of the identification (JSON)", hidden=True)
        _add(obj, "App::PropertyInteger", "Rank", "Identifiability",
             "Numerical rank of the identification Jacobian (-1: the method gives none)",
             read_only=True)
        _add(obj, "App::PropertyInteger", "Unknowns", "Identifiability",
             "Unknowns the method identifies (-1: the method gives none)", read_only=True)
        _add(obj, "App::PropertyFloat", "Condition", "Identifiability",
             "Condition number of the column-scaled identification Jacobian (-1: none)",
             read_only=True)
        _add(obj, "App::PropertyString", "StatisticsJson", "Identifiability",
             "Residual statistics of the fit (JSON)", hidden=True)
        _add(obj, "App::PropertyStringList", "Residuals", "Identifiability",
             "How well the identified model fits the probe points", read_only=True)
        _add(obj, "App::PropertyString", "OutliersJson", "Identifiability",
             "Probe points detected as mis-touched (JSON list)", hidden=True)
        _add(obj, "App::PropertyStringList", "LeftOutPoints", "Identifiability",
             "Probe points left out as mis-touched: pose, plane, point, how far off, file "
             "and line", read_only=True)
        _add(obj, "App::PropertyString", "PoseErrorsJson", "Pose errors",
             "Per-pose errors reached - desired before and after calibration (JSON; um and "
             "arc-minutes)", hidden=True)
        _add(obj, "App::PropertyString", "PoseErrorsKind", "Pose errors",
             "'verification' (fresh poses driven with each model) or 'calibration poses' "
             "(the models' predictions of the measured poses)", read_only=True)
        _add(obj, "App::PropertyFloatList", "RmsBefore", "Pose errors",
             "RMS pose errors before calibration: x, y, z (um), phi, theta, psi (arc-minutes)",
             read_only=True)
        _add(obj, "App::PropertyFloatList", "RmsAfter", "Pose errors",
             "RMS pose errors after calibration: x, y, z (um), phi, theta, psi (arc-minutes)",
             read_only=True)
        _add(obj, "App::PropertyString", "StaleBecause", "Result",
             "Why this Result no longer describes its session's measurements (empty: it does)",
             read_only=True)
        _add(obj, "App::PropertyLink", "TableI", "Tables",
             "Spreadsheet: nominal and identified parameters per link (paper's Table I)")
        _add(obj, "App::PropertyLink", "TableII", "Tables",
             "Spreadsheet: RMS pose errors before and after (paper's Table II)")


class VerificationProxy(_Proxy):
    """The paper's verification (IV.B) of a Result: the desired poses driven with the
    nominal and with the Result, measured, Table II before/after (``make_verification``)."""

    Type = "ThreePlanes::Verification"

    def add_properties(self, obj):
        # Hidden: a plain link would make the Result a child of this group, and an object
        # is in one group only (the Result is the session's).
        _add(obj, "App::PropertyLinkHidden", "Result", "Verification",
             "The Result whose parameters drove the robot in the 'after' run")
        _add(obj, "App::PropertyString", "DesiredPoses", "Verification",
             "The desired poses file (pose,x,y,z,phi,theta,psi; mm, deg)", read_only=True)
        _add(obj, "App::PropertyStringList", "BeforePoints", "Verification",
             "Probe points of the desired poses driven with the nominal", read_only=True)
        _add(obj, "App::PropertyStringList", "AfterPoints", "Verification",
             "Probe points of the desired poses driven with the Result", read_only=True)
        _add(obj, "App::PropertyIntegerList", "Poses", "Verification",
             "Pose numbers verified (home excluded)", read_only=True)
        _add(obj, "App::PropertyString", "ErrorsJson", "Pose errors",
             "Per-pose errors reached - desired, before and after (JSON; um and arc-minutes)",
             hidden=True)
        _add(obj, "App::PropertyFloatList", "RmsBefore", "Pose errors",
             "RMS pose errors with the nominal: x, y, z (um), phi, theta, psi (arc-minutes)",
             read_only=True)
        _add(obj, "App::PropertyFloatList", "RmsAfter", "Pose errors",
             "RMS pose errors with the Result: x, y, z (um), phi, theta, psi (arc-minutes)",
             read_only=True)
        _add(obj, "App::PropertyLink", "TableII", "Tables",
             "Spreadsheet: RMS pose errors before and after (paper's Table II)")


#: Proxy class by kind, for the make-functions.
PROXIES = {cls.Type: cls for cls in (PlanesProxy, SessionProxy, MeasurementProxy, ResultProxy,
                                     VerificationProxy)}
