"""Make-functions: the only way scripts and GUI commands change a document.

Every function that changes the document does it in ONE transaction: on any
error the transaction is aborted and the document is as it was (no object
half-made, no property half-set), and the error propagates (bad input is an
:class:`~ThreePlanesWorkbench.core.errors.InputError`). When the caller already
has a transaction open (a GUI command, a script grouping several steps),
the function joins it and the caller decides.

Typical use (``freecadcmd``)::

    from ThreePlanesWorkbench.document import make
    planes = make.make_planes(doc, (solid, "Face6"), (solid, "Face3"), (solid, "Face9"))
    session = make.make_session(doc, nominal, planes=planes, nominal_source="nominal.json")
    make.import_files(session, "points.csv", "motors.csv")
    result = make.calibrate_session(session)     # Result with Table I and Table II sheets
"""

import contextlib
import json

import numpy as np

import FreeCAD
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import PLANE_NAMES, Measurements, parse_plane_map
from ThreePlanesWorkbench.document import geometry, sheets, view_hook
from ThreePlanesWorkbench.document.cad_nominal import read_nominal_from_cad
from ThreePlanesWorkbench.document.conversions import placement_from_matrix, vector
from ThreePlanesWorkbench.document.objects import (METHODS, PLANE_PROPERTY_PREFIX,
                                                   MeasurementProxy, PlanesProxy, ResultProxy,
                                                   SessionProxy, kind_of, require_kind)
from ThreePlanesWorkbench.document.robot_object import robot_nominal
from ThreePlanesWorkbench.engine.calibrate.calibration import motors_table, pair_poses
from ThreePlanesWorkbench.engine.calibrate.model_calibration import calibrate_model
from ThreePlanesWorkbench.engine.measure.campaign_frames import measured_frames
from ThreePlanesWorkbench.engine.measure.poses import mean_transform
from ThreePlanesWorkbench.engine.robot.kinematics import forward_kinematics
from ThreePlanesWorkbench.engine.robot.params import RobotParameters, link_parameter_labels
from ThreePlanesWorkbench.engine.verify.verification import pose_errors
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.formats.tables import read_motors
from ThreePlanesWorkbench.report import tables


@contextlib.contextmanager
def transaction(doc, name):
    """One undoable step named ``name``: committed on success, aborted on any exception.

    Joins a transaction the caller already opened. Documents opened by a
    plain script have undo switched off (``UndoMode`` 0), which would make
    abort a no-op; it is switched on here.
    """
    if doc.HasPendingTransaction or FreeCAD.getActiveTransaction() is not None:
        yield
        return
    if not doc.UndoMode:
        doc.UndoMode = 1
    doc.openTransaction(name)
    try:
        yield
    except BaseException:
        abort_transaction(doc)
        raise
    doc.commitTransaction()


def abort_transaction(doc):
    """Abort ``doc``'s transaction, and the application's one with it.

    A transaction in which nothing changed (a step refused before its first
    change) is only the application's *active* transaction: ``abortTransaction``
    leaves it open, and the next change of any document (a calibration) would
    join it under its name. It is closed here.
    """
    doc.abortTransaction()
    if FreeCAD.getActiveTransaction() is not None:
        FreeCAD.closeActiveTransaction(True)


def _recompute(doc, objects):
    """Recompute and raise an InputError naming the first object that failed."""
    doc.recompute()
    for obj in objects:
        if "Invalid" in obj.State or "Error" in obj.State:
            message = obj.getStatusString() if hasattr(obj, "getStatusString") else "invalid"
            raise InputError(f"{obj.Label}: {message}", element=obj.Label)


def _new(doc, type_name, proxy_class, name, label=None):
    obj = doc.addObject(type_name, name)
    proxy_class(obj)
    if label:
        obj.Label = label
    view_hook.attach(obj)
    return obj


def _links(face):
    """``(obj, "Face3")`` or ``(obj, ["Face3"])`` -> ``(obj, ["Face3"])``."""
    if not isinstance(face, (tuple, list)) or len(face) != 2:
        raise InputError(f"a face is given as (object, 'FaceN'), not {face!r}")
    obj, sub = face
    subs = [sub] if isinstance(sub, str) else list(sub)
    return obj, subs


# -- planes -----------------------------------------------------------------------
def make_planes(doc, alpha, beta, gamma, label="Planes"):
    """The three planes on the CAD model: ``(object, "FaceN")`` for alpha, beta and gamma.

    Refuses (InputError, document unchanged) a face that is not planar or not
    of a solid, the same face twice, and a degenerate triple (planes nearly
    parallel, normals nearly coplanar). Returns the ``ThreePlanes::Planes``
    object, whose ``NominalFrame`` is the platform frame the faces define.
    """
    links = [_links(f) for f in (alpha, beta, gamma)]
    with transaction(doc, "Pick the three planes"):
        obj = _new(doc, "App::FeaturePython", PlanesProxy, "Planes", label)
        for name, link in zip(PLANE_NAMES, links):
            setattr(obj, name.capitalize(), link)
        _check_planes(obj)
        _recompute(doc, [obj])
    return obj


def set_planes(planes_obj, alpha=None, beta=None, gamma=None):
    """Re-pick some of the faces of a Planes object (one transaction, checked as make_planes)."""
    require_kind(planes_obj, PlanesProxy.Type)
    doc = planes_obj.Document
    with transaction(doc, "Change the three planes"):
        for name, face in zip(PLANE_NAMES, (alpha, beta, gamma)):
            if face is not None:
                setattr(planes_obj, name.capitalize(), _links(face))
        _check_planes(planes_obj)
        _recompute(doc, [planes_obj])
    return planes_obj


def _check_planes(obj):
    """Run the Planes checks directly (so their message reaches the caller as it is) and
    make the object depend on the containers that place its faces."""
    geometry.nominal_frame(geometry.planes_of(obj))
    containers = []
    for name in PLANE_NAMES:
        target, subs = getattr(obj, name.capitalize())
        owner, _ = geometry.resolve_element(target, subs[0])
        containers.extend(c for c in geometry.containers(owner) if c not in containers)
    obj.Containers = containers


# -- session ------------------------------------------------------------------------
def make_session(doc, nominal, planes=None, nominal_source="", plane_map="", probe_radius=0.0,
                 compensated=True, method="full", label="Session", robot=None):
    """A calibration session holding the nominal parameters and the measurement settings.

    ``nominal`` is a :class:`RobotParameters` (validated here), or None with
    ``robot``, a ``ThreePlanes::Robot`` whose current nominal the session
    takes and records (``Robot``, ``NominalSource`` "Robot: <label>"; each
    calibration takes the Robot's nominal again, see
    :func:`nominal_from_robot`); ``planes`` the Planes object, if any
    (default: the Robot's); ``plane_map`` the CMM labels of the planes
    (``alpha=LABEL,beta=LABEL,gamma=LABEL``).
    """
    _check_settings(plane_map, probe_radius, method)
    if robot is not None:
        if nominal is not None:
            raise InputError("give the nominal or the Robot it comes from, not both")
        nominal = robot_nominal(robot)
        nominal_source = nominal_source or robot_source(robot)
        planes = robot.Planes if planes is None else planes
    if planes is not None:
        require_kind(planes, PlanesProxy.Type)
    nominal_json = nominal.validate(nominal_source or None).to_json()
    with transaction(doc, "New calibration session"):
        obj = _new(doc, "App::DocumentObjectGroupPython", SessionProxy, "Session", label)
        obj.Planes = planes
        obj.Robot = robot
        obj.NominalJson = nominal_json
        obj.NominalSource = nominal_source
        obj.PlaneMap = plane_map
        obj.ProbeRadius = float(probe_radius)
        obj.Compensated = bool(compensated)
        obj.Method = method
        _recompute(doc, [obj])
    return obj


def _check_settings(plane_map, probe_radius, method):
    parse_plane_map(plane_map)
    if not (np.isfinite(probe_radius) and probe_radius >= 0):
        raise InputError(f"probe radius {probe_radius!r} mm must be a finite number >= 0")
    if method not in METHODS:
        raise InputError(f"unknown method {method!r} (use {' or '.join(METHODS)})")


def set_nominal(session, nominal, source=""):
    """Replace the session's nominal parameters (validated; one transaction)."""
    require_kind(session, SessionProxy.Type)
    text = nominal.validate(source or None).to_json()
    with transaction(session.Document, "Set the nominal parameters"):
        session.NominalJson = text
        session.NominalSource = source
    return session


def nominal_from_cad(session, container=None):
    """Set the session's nominal parameters from the robot drawn in the document.

    Uses the session's Planes object for the base frame and the naming
    convention of :mod:`ThreePlanesWorkbench.document.cad_nominal`; one
    transaction. Returns the parameters.
    """
    require_kind(session, SessionProxy.Type)
    if session.Planes is None:
        raise InputError(f"{session.Label} has no Planes object to place the base frame",
                         element=session.Label)
    params = read_nominal_from_cad(session.Planes, container)
    where = container.Label if container is not None else session.Document.Name
    set_nominal(session, params, f"CAD model: {where}")
    return params


def robot_source(robot):
    """A Session's ``NominalSource`` for a nominal taken from ``robot``."""
    return f"Robot: {robot.Label}"


def nominal_from_robot(session):
    """Take the session's Robot's current nominal (the CAD model may have changed since).

    A session without a Robot keeps its nominal. When the Robot's nominal
    differs from the session's, the session's is replaced (one transaction;
    ``NominalSource`` says so). Returns the session's nominal
    :class:`RobotParameters`; raises :class:`InputError` when the Robot fails a check.
    """
    require_kind(session, SessionProxy.Type)
    robot = getattr(session, "Robot", None)
    if robot is None:
        return session_nominal(session)
    params = robot_nominal(robot)
    if params.to_json() != session.NominalJson:
        set_nominal(session, params, robot_source(robot))
    return session_nominal(session)


def session_nominal(session):
    """The session's nominal parameters as :class:`RobotParameters`."""
    require_kind(session, SessionProxy.Type)
    if not session.NominalJson:
        raise InputError(f"{session.Label} has no nominal parameters", element=session.Label)
    return RobotParameters.from_dict(json.loads(session.NominalJson),
                                     source=f"{session.Label}.NominalJson")


def children(session, kind):
    """The session's objects of ``kind`` (e.g. ``ThreePlanes::Measurement``), in group order."""
    return [o for o in session.Group if kind_of(o) == kind]


# -- measurements -----------------------------------------------------------------------
def import_measurements(session, measurements, motors, replace=True, motors_source=None,
                        diagnostics=None):
    """Add the measured poses to a session: one Measurement object per pose.

    ``measurements`` are probe points with labels mapped to alpha/beta/gamma
    (``read_points(paths, plane_map)``); ``motors`` ``{pose: h}`` or
    ``(pose_numbers, h)`` as ``read_motors`` returns. Every pose is fitted
    and its frame checked BEFORE anything is added; any bad pose refuses the
    whole import. ``replace`` removes the session's previous measurements (in
    the same transaction); otherwise pose numbers must be new. Returns the
    Measurement objects, ordered by pose. What the pairing and the frames find odd
    goes to ``diagnostics`` (:class:`~ThreePlanesWorkbench.core.diagnostics.Diagnostics`;
    None: issued as warnings).
    """

    require_kind(session, SessionProxy.Type)
    doc = session.Document
    old = children(session, MeasurementProxy.Type)
    if not replace:
        known = {o.Pose for o in old}
        clash = sorted(known & set(measurements.poses()))
        if clash:
            raise InputError(f"already has the {poses_text(clash)} being added: number "
                             f"the new poses after {max(known)}, or replace the measurements",
                             element=session.Label)
        merged = Measurements(list(session_measurements(session).planes) +
                              list(measurements.planes))
        table = dict(session_motors(session))
        table.update(_motor_dict(motors))
        measurements, motors = merged, table
        old_objects = old
    else:
        old_objects = []
    measurements.require_planes()
    poses, h, is_home = pair_poses(measurements, motors, motors_source,
                                   diagnostics=diagnostics)
    mTp_by_pose = measured_frames(measurements, diagnostics=diagnostics)
    mTp = np.array([mTp_by_pose[p] for p in poses])
    home = mean_transform(mTp[is_home])
    home_placement = placement_from_matrix(home)
    by_pose = measurements.by_pose()
    settings = (bool(session.Compensated), float(session.ProbeRadius.Value))
    with transaction(doc, "Import measurements"):
        for obj in old if replace else []:
            doc.removeObject(obj.Name)
        if replace and old:
            mark_stale(session, f"its measurements were replaced by {len(poses)} poses")
        created = []
        for pose, row in zip(poses, h):
            if pose in {o.Pose for o in old_objects}:
                continue
            obj = _new(doc, "App::FeaturePython", MeasurementProxy, "Measurement",
                       f"Pose {pose}")
            _fill_measurement(obj, pose, row, by_pose[pose], settings)
            session.addObject(obj)
            created.append(obj)
        for obj in old_objects + created:
            obj.HomeFrame = home_placement
        _recompute(doc, old_objects + created)
    return sorted(old_objects + created, key=lambda o: o.Pose)


def poses_text(poses):
    """``"pose 3"``, ``"2 poses 3, 7"`` or ``"21 poses 0-20"`` (a run of numbers as a range)."""
    poses = sorted(poses)
    if len(poses) == 1:
        return f"pose {poses[0]}"
    if poses == list(range(poses[0], poses[-1] + 1)):
        return f"{len(poses)} poses {poses[0]}-{poses[-1]}"
    shown = ", ".join(map(str, poses[:8])) + (", ..." if len(poses) > 8 else "")
    return f"{len(poses)} poses {shown}"


#: What a stale Result's label ends with.
STALE_SUFFIX = " (stale)"


def mark_stale(session, reason):
    """Mark the session's Results stale: ``StaleBecause`` says why, the label ends with
    :data:`STALE_SUFFIX` (undone with the step that made them stale)."""
    for result in children(session, ResultProxy.Type):
        if not result.StaleBecause:
            result.StaleBecause = reason
            result.Label = result.Label + STALE_SUFFIX


def import_files(session, points, motors, replace=True):
    """Read the CMM files and the motor displacements and import them (one transaction).

    ``points`` is a path or a list of paths (CSV, DMIS, QIF files or folders),
    read with the session's ``PlaneMap``; ``motors`` the motor displacements CSV.
    """
    require_kind(session, SessionProxy.Type)
    measurements = read_points(points, parse_plane_map(session.PlaneMap))
    return import_measurements(session, measurements, read_motors(motors), replace=replace,
                               motors_source=motors)


def _motor_dict(motors):
    return motors_table(motors)


def _fill_measurement(obj, pose, h, planes, settings):
    obj.Pose = int(pose)
    obj.MotorDisplacements = [float(v) for v in h]
    sources = sorted({p.source for p in planes.values() if p.source})
    obj.Source = ", ".join(sources)
    compensated, radius = settings
    first = next(iter(planes.values()))
    # The reader knows whether its points are compensated; the session setting
    # applies to files that cannot say (CSV).
    obj.Compensated = first.compensated and compensated
    obj.ProbeRadius = first.probe_radius if first.probe_radius else radius
    for name in PLANE_NAMES:
        pp = planes[name]
        prefix = PLANE_PROPERTY_PREFIX[name]
        setattr(obj, f"{prefix}Points", [vector(p) for p in pp.xyz])
        setattr(obj, f"{prefix}Vectors", [] if pp.ijk is None else [vector(v) for v in pp.ijk])
        setattr(obj, f"{prefix}Feature", [] if pp.fitted is None else
                [float(v) for v in np.concatenate([np.ravel(pp.fitted[0]),
                                                   np.ravel(pp.fitted[1])])])


def session_measurements(session):
    """The session's probe points as engine :class:`Measurements` (all poses)."""
    out = Measurements()
    for obj in children(session, MeasurementProxy.Type):
        out.planes += geometry.measurement_points(obj).planes
    return out


def session_motors(session):
    """``{pose: h (6,)}`` of the session's measurements."""
    return {o.Pose: np.array(o.MotorDisplacements, dtype=float)
            for o in children(session, MeasurementProxy.Type)}


# -- calibration and result ------------------------------------------------------------------
def calibrate_session(session, method=None, progress=None, pose_errors=None, label="Result",
                      diagnostics=None, model="geometric", screw_pitch_mm=None, gravity=None):
    """Calibrate from the session's measurements and add the Result (one transaction).

    A session made from a Robot first takes the Robot's current nominal
    (:func:`nominal_from_robot`). The computation runs first, outside any
    transaction; only the Result is written. ``pose_errors`` as for :func:`make_result`.
    The calibration's diagnostics are kept in the Result (``Warnings``) and also
    given to ``diagnostics`` (None: issued as warnings). ``model``, ``screw_pitch_mm``
    (mm) and ``gravity`` ((3,) in {b}) as for ``engine.calibrate.model_calibration.calibrate_model``:
    the drive and compliance terms go into the Result's ParametersJson.
    """
    nominal = nominal_from_robot(session)
    measurements = session_measurements(session)
    if not measurements.planes:
        raise InputError(f"{session.Label} has no measurements", element=session.Label)
    # The chosen model, checked against the CMM's noise (engine/identify/adequacy.py).
    calibration = calibrate_model(nominal, measurements, session_motors(session),
                                  method=method or session.Method, progress=progress,
                                  diagnostics=diagnostics, model=model,
                                  screw_pitch_mm=screw_pitch_mm, gravity=gravity)
    return make_result(session, calibration, nominal, pose_errors=pose_errors, label=label,
                       warnings=[str(d) for d in calibration.diagnostics])


def calibration_pose_errors(nominal, calibration):
    """Errors on the calibration poses: measured bTp against each model's prediction.

    For every calibration pose the model predicts the pose from the motor
    displacements (forward kinematics); the error is measured - predicted, in
    um and arc-minutes (``engine.verify.verification.pose_errors``), before (nominal)
    and after (identified). The measured poses are those in the base frame the
    calibration estimated when it did (the full method: free of the home
    measurement's own noise, which eqn 6 adds to every pose), else eqn 6's.
    These are fit residuals, not an independent verification; poses where
    either prediction does not converge are left out.
    """
    h = np.asarray(calibration.h, dtype=float)
    before, info_b = forward_kinematics(nominal, h, full_output=True)
    after, info_a = forward_kinematics(calibration.params, h, full_output=True)
    ok = info_b["converged"] & info_a["converged"]
    measured = (calibration.measured_poses if calibration.measured_in_base is None
                else calibration.measured_in_base)[ok]
    return {"kind": "calibration poses",
            "pose_numbers": [int(p) for p, good in zip(calibration.poses, ok) if good],
            "before": pose_errors(before[ok], measured),
            "after": pose_errors(after[ok], measured)}


def make_result(session, calibration, nominal=None, pose_errors=None, label="Result",
                warnings=()):
    """Store a calibration's outcome in the session: a Result with Table I and Table II.

    ``calibration`` is an ``engine.identify.calibration_result.CalibrationResult``;
    ``nominal`` the parameters it started from (default: the session's).
    ``pose_errors`` is ``{"kind": "verification"|"calibration poses",
    "pose_numbers": [...], "before": (K, 6), "after": (K, 6)}`` in um and
    arc-minutes (``engine.verify.verification.pose_errors``), optionally with
    ``"desired"`` poses (K, 6); by default :func:`calibration_pose_errors`.
    ``warnings`` are the texts of the ThreePlanesWarnings the calibration gave
    (kept in the Result's ``Warnings``, shown again with it).
    """
    require_kind(session, SessionProxy.Type)
    nominal = session_nominal(session) if nominal is None else nominal
    errors = calibration_pose_errors(nominal, calibration) if pose_errors is None else pose_errors
    before = np.asarray(errors["before"], dtype=float).reshape(-1, 6)
    after = np.asarray(errors["after"], dtype=float).reshape(-1, 6)
    if before.shape != after.shape or not len(before):
        raise InputError(f"pose errors before {before.shape} and after {after.shape} must be "
                         f"non-empty and of the same shape")
    table_one = tables.table_one_rows(nominal, calibration.params, calibration.std)
    table_two = tables.table_two_rows(before, after)
    data = calibration.to_dict()
    errors_json = {"kind": errors["kind"],
                   "columns": list(tables.POSE_VARIABLES),
                   "units": dict(zip(tables.POSE_VARIABLES, tables.REPORT_UNITS)),
                   "pose_numbers": [int(p) for p in errors.get("pose_numbers",
                                                              range(1, len(before) + 1))],
                   "before": before.tolist(), "after": after.tolist()}
    if errors.get("desired") is not None:
        errors_json["desired"] = np.asarray(errors["desired"], dtype=float).tolist()
    doc = session.Document
    with transaction(doc, "Calibration result"):
        obj = _new(doc, "App::DocumentObjectGroupPython", ResultProxy, "Result", label)
        obj.ParametersJson = json.dumps(data, indent=2, allow_nan=False)
        obj.NominalJson = nominal.to_json()
        obj.Method = calibration.method
        obj.StandardDeviations = [float(v) for v in calibration.std]
        obj.ParameterLabels = link_parameter_labels()
        obj.PosesUsed = [int(p) for p in calibration.poses]
        obj.Warnings = [str(w) for w in warnings]
        obj.IdentifiabilityJson = json.dumps(data["identifiability"], indent=2)
        ident = data["identifiability"]
        obj.Rank = _number(ident.get("rank"), int)
        obj.Unknowns = _number(ident.get("unknowns"), int)
        obj.Condition = _number(ident.get("condition"), float)
        obj.StatisticsJson = json.dumps(data["statistics"], indent=2)
        obj.OutliersJson = json.dumps(data["outliers"], indent=2)
        obj.PoseErrorsJson = json.dumps(errors_json)
        obj.PoseErrorsKind = errors["kind"]
        obj.RmsBefore = [row[2] for row in table_two]
        obj.RmsAfter = [row[3] for row in table_two]
        obj.TableI = _sheet(doc, "TableI", f"{obj.Label} Table I", _table_one_cells(table_one))
        obj.TableII = _sheet(doc, "TableII", f"{obj.Label} Table II",
                             _table_two_cells(table_two, errors["kind"]))
        obj.addObject(obj.TableI)
        obj.addObject(obj.TableII)
        session.addObject(obj)
        _recompute(doc, [obj, obj.TableI, obj.TableII])
    return obj


def _number(value, kind):
    """``kind(value)`` for a JSON number, -1 ("not given") otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return kind(-1)
    return kind(value)


def _table_one_cells(rows):
    cells = [["link", "parameter", "nominal", "identified", "identified - nominal", "std"]]
    for link, name, nominal, identified, std, _truth in rows:
        # Deviations and std of lengths are micrometres: at FreeCAD's 2 decimals
        # their millimetres read 0.00. The direction cosines u have no unit.
        unit = None if name.startswith("u") else "um"
        cells.append([link, f"{name[0]}{link}{name[1:]}", nominal, identified,
                      sheets.Shown(identified - nominal, unit),
                      None if std is None else sheets.Shown(std, unit)])
    return cells


def _table_two_cells(rows, kind):
    cells = [["pose variable", "unit", "pre-calibration", "post-calibration"]]
    cells += [[name, "arcmin" if unit == "'" else unit, b, a] for name, unit, b, a in rows]
    cells.append([])
    cells.append([f"RMS over the {kind}"])
    return cells


def _sheet(doc, name, label, cells):
    """A Spreadsheet with ``cells`` (:func:`sheets.write_sheet`), its columns fitted."""
    sheet = doc.addObject("Spreadsheet::Sheet", name)
    sheet.Label = label
    return sheets.write_sheet(sheet, cells)


def result_report_data(result, title=None):
    """A :class:`~ThreePlanesWorkbench.report.html.ReportData` of a Result object.

    Everything comes from the Result's properties, so a saved document's
    report can be written again (``report.html.write_report``).
    """
    # Late on purpose: report.html loads matplotlib (seconds), needed only for a report.
    from ThreePlanesWorkbench.report.html import ReportData
    require_kind(result, ResultProxy.Type)
    errors = json.loads(result.PoseErrorsJson)
    identified = RobotParameters.from_dict(json.loads(result.ParametersJson), validate=False)
    nominal = RobotParameters.from_dict(json.loads(result.NominalJson), validate=False)
    kind = errors["kind"]
    return ReportData(nominal=nominal, identified=identified,
                      errors_before=np.array(errors["before"], dtype=float).reshape(-1, 6),
                      errors_after=np.array(errors["after"], dtype=float).reshape(-1, 6),
                      std=np.array(result.StandardDeviations, dtype=float),
                      pose_numbers=np.array(errors["pose_numbers"]),
                      title=title or f"ThreePlanes calibration: {result.Label}",
                      method=result.Method,
                      pose_label="verification pose" if kind == "verification"
                      else "calibration pose",
                      summary={"document": result.Document.Name, "pose errors": kind})


# -- objects of a document -----------------------------------------------------------------------
def find(doc, kind):
    """The document's objects of ``kind`` (``"ThreePlanes::Session"`` ...)."""
    return [o for o in doc.Objects if kind_of(o) == kind]
