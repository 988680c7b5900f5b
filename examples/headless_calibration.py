"""Calibrate a robot from your own CMM files, headless, into a FreeCAD document and a report.

Run with FreeCAD's console (FreeCAD 0.20 refuses ``--pass``, so the inputs
come from environment variables)::

    TP_POINTS=points.csv TP_MOTORS=motors.csv TP_NOMINAL=nominal.json \\
    TP_OUT=calibration-output freecadcmd examples/headless_calibration.py

Variables
    TP_POINTS   probe points: a SPEC CSV, DMIS/QIF files or folders
                (several separated by ``:``)                           required
    TP_MOTORS   motor displacements CSV (pose,h1..h6)                  required
    TP_NOMINAL  nominal parameters JSON (SPEC schema), or
    TP_CAD      a FreeCAD document with a ThreePlanes Planes object on the
                end-effector and either a ThreePlanes Robot object bound
                to the model's joints and tracks (Define the robot), or the
                robot drawn by the naming convention (P1..P6, B1..B6,
                T1..T6, L1..L6; a Robot bound to them is added): the
                nominal is the Robot's, the session records the Robot and
                is added to a copy of that document                    one of the two
    TP_ROBOT    label of the Robot object to use when TP_CAD holds several  optional
    TP_PLANES   CMM labels of the planes: alpha=A,beta=B,gamma=C       optional
    TP_METHOD   full (default) or seed                                 optional
    TP_PROBE_RADIUS  probe radius, mm, for uncompensated points        optional
    TP_OUT      output folder (default calibration-output)             optional

Writes TP_OUT/calibration.FCStd (session, measurements, result with Table I and
Table II spreadsheets), calibrated.json and report.html with the plots. The
before/after pose errors are those of the calibration poses (each model's
forward kinematics against the measured poses), not an independent
verification. Exit status 0 on success, 2 on bad input (one line on stderr).
"""

import os
import sys


def _find_workbench():
    """Import the workbench: installed as an addon, or from this checkout."""
    try:
        import ThreePlanesWorkbench
    except ImportError:
        sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _robot_of(doc, planes, label, path):
    """The document's Robot object (``label`` chooses among several), or one bound to a
    model drawn by the naming convention."""
    from ThreePlanesWorkbench.document import kinds, make_robot, robot_features
    from ThreePlanesWorkbench.core.errors import InputError
    robots = kinds.find(doc, "ThreePlanes::Robot")
    if label:
        robots = [r for r in robots if r.Label == label]
        if len(robots) != 1:
            raise InputError(f"no Robot object labelled {label!r}", file=path)
    if len(robots) > 1:
        raise InputError(f"the document holds {len(robots)} Robot objects "
                         f"({', '.join(r.Label for r in robots)}): set TP_ROBOT", file=path)
    if robots:
        return robots[0]
    return make_robot.make_robot(doc, planes, robot_features.picks_from_naming_convention(doc))


def main():
    _find_workbench()
    import FreeCAD
    from ThreePlanesWorkbench.document import (make_measurements, make_result, make_session,
                                               session_contents)
    from ThreePlanesWorkbench.document.kinds import kind_of
    from ThreePlanesWorkbench.document.save import save_document
    from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
    from ThreePlanesWorkbench.core.errors import InputError
    from ThreePlanesWorkbench.core.plane_map import parse_plane_map
    from ThreePlanesWorkbench.report.html import ReportData, text_tables, write_report
    from ThreePlanesWorkbench.usecases.calibration_pose_errors import calibration_pose_errors
    from ThreePlanesWorkbench.usecases.parameter_files import read_parameters, write_result

    import warnings
    from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning

    said = []   # kept in the Result too

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, ThreePlanesWarning):
            said.append(str(message))
            print(f"warning: {message}", file=sys.stderr)
        else:
            sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))

    warnings.showwarning = show
    env = os.environ
    try:
        for name in ("TP_POINTS", "TP_MOTORS"):
            if not env.get(name):
                raise InputError(f"set {name} (see the header of {os.path.basename(__file__)})")
        if bool(env.get("TP_NOMINAL")) == bool(env.get("TP_CAD")):
            raise InputError("set exactly one of TP_NOMINAL (a JSON file) and TP_CAD "
                             "(a FreeCAD document with the robot model)")
        method = env.get("TP_METHOD", "full")
        out = os.path.abspath(env.get("TP_OUT", "calibration-output"))
        plane_text = env.get("TP_PLANES", "")
        try:
            probe_radius = float(env.get("TP_PROBE_RADIUS", "0"))
        except ValueError:
            raise InputError(f"TP_PROBE_RADIUS={env['TP_PROBE_RADIUS']!r} is not a number") \
                from None
        parse_plane_map(plane_text)  # a bad map is refused before anything is read

        if env.get("TP_CAD"):
            if not os.path.isfile(env["TP_CAD"]):
                raise InputError("no such file", file=env["TP_CAD"])
            doc = FreeCAD.openDocument(os.path.abspath(env["TP_CAD"]))
            planes = [o for o in doc.Objects if kind_of(o) == "ThreePlanes::Planes"]
            if len(planes) != 1:
                raise InputError(f"the document must hold one ThreePlanes Planes object, it "
                                 f"holds {len(planes)}", file=env["TP_CAD"])
            planes = planes[0]
            robot = _robot_of(doc, planes, env.get("TP_ROBOT"), env["TP_CAD"])
            nominal = None
            source = f"Robot: {robot.Label} in {os.path.basename(env['TP_CAD'])}"
        else:
            doc = FreeCAD.newDocument("calibration")
            planes = robot = None
            nominal = read_parameters(env["TP_NOMINAL"])
            source = env["TP_NOMINAL"]

        session = make_session.make_session(doc, nominal, planes=planes, nominal_source=source,
                                            plane_map=plane_text, probe_radius=probe_radius,
                                            method=method, robot=robot)
        nominal = session_contents.session_nominal(session)
        make_measurements.import_files(session, env["TP_POINTS"].split(":"), env["TP_MOTORS"])
        calibration = calibrate(nominal, session_contents.session_measurements(session),
                                session_contents.session_motors(session), method=method,
                                motors_source=env["TP_MOTORS"])
        errors = calibration_pose_errors(nominal, calibration)
        result = make_result.make_result(session, calibration, nominal, pose_errors=errors,
                                         warnings=said)
        data = ReportData(nominal=nominal, identified=calibration.params,
                          errors_before=errors["before"], errors_after=errors["after"],
                          std=calibration.std, pose_numbers=errors["pose_numbers"],
                          method=calibration.method, pose_label="calibration pose",
                          title="ThreePlanes calibration (errors on the calibration poses)",
                          summary={"nominal parameters": source,
                                   "poses": str(len(calibration.poses)),
                                   "pose errors": "each model's forward kinematics against "
                                                  "the measured poses (fit, not verification)"})
        os.makedirs(out, exist_ok=True)
        page = write_report(out, data)
        write_result(os.path.join(out, "calibrated.json"), calibration)
        fcstd = os.path.join(out, "calibration.FCStd")
        save_document(doc, fcstd)  # with the view data FreeCAD's GUI needs to show it
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(text_tables(data))
    predicted = calibration.statistics.get("predicted_pose_error")
    if predicted is not None:
        # Table II above is in-sample; this is what a verification would show.
        if predicted["position_um"] is None:
            print(f"at new poses: {predicted['note']}")
        else:
            print(f"at new poses within the calibrated range (predicted from the covariance): "
                  f"{predicted['position_um']:.3g} um, {predicted['angle_arcmin']:.3g}' RMS")
    print(f"document: {fcstd} ({result.Label})")
    print(f"report:   {page}")
    return 0


status = main()
# freecadcmd does not flush Python's output at exit when it goes to a pipe or file.
sys.stdout.flush()
sys.stderr.flush()
sys.exit(status)
