"""The demo's document: the embedded default robot drawn and bound, its session measured
on the digital twin, calibrated, verified and saved with the demo's files.

The steps of ``cli/demo.py`` (which prints between them), each in the document: the
twin's parts are ``usecases.twin_demo``'s. Lengths in mm, pose errors in um and
arc-minutes.
"""

import os
import time

import FreeCAD
from ThreePlanesWorkbench.document import (demo_model, make_measurements, make_planes,
                                           make_robot, make_session, robot_features, save,
                                           session_contents)
from ThreePlanesWorkbench.document.make_result import make_result
from ThreePlanesWorkbench.formats.atomic import all_or_none
from ThreePlanesWorkbench.formats.output_paths import make_folder
from ThreePlanesWorkbench.usecases.measured_calibration import calibrate_measured
from ThreePlanesWorkbench.usecases.twin_demo import measure_twin, verify_on_twin, write_demo_files


def build(twin, method):
    """A new document with the twin's nominal robot drawn on the CMM's table, its three
    planes picked, a Robot bound to the model and a session started from the Robot's
    nominal; ``{"doc", "planes", "robot", "session", "nominal"}``."""
    doc = FreeCAD.newDocument("calibration")
    built = demo_model.build_robot(doc, twin.nominal, dTb=twin.mTb)
    ee, faces = built["end_effector"], built["faces"]
    planes = make_planes.make_planes(doc, (ee, faces["alpha"]), (ee, faces["beta"]),
                                     (ee, faces["gamma"]))
    robot = make_robot.make_robot(
        doc, planes, robot_features.picks_from_naming_convention(doc, container=built["robot"]))
    session = make_session.make_session(doc, None, robot=robot, method=method)
    return {"doc": doc, "planes": planes, "robot": robot, "session": session,
            "nominal": session_contents.session_nominal(session)}


def measure(session, twin, poses, diagnostics):
    """The twin measured at home and ``poses`` poses, imported into ``session``;
    ``(pose_numbers, h, measurements)`` as :func:`.twin_demo.measure_twin`."""
    pose_numbers, h, measurements = measure_twin(twin, poses)
    make_measurements.import_measurements(session, measurements, (pose_numbers, h),
                                          diagnostics=diagnostics)
    return pose_numbers, h, measurements


def calibrate(session, nominal, method, progress, diagnostics):
    """The session's measurements calibrated from ``nominal``; ``(CalibrationResult,
    seconds the calibration took)``."""
    started = time.time()
    calibration = calibrate_measured(nominal, session_contents.session_measurements(session),
                                     session_contents.session_motors(session),
                                     method=method, progress=progress,
                                     diagnostics=diagnostics)["result"]
    return calibration, time.time() - started


def verify(session, twin, nominal, calibration, count, diagnostics):
    """The paper's verification on the twin (:func:`.twin_demo.verify_on_twin`) kept with
    the calibration as the session's Result; ``(errors, true_runs, Result)``."""
    errors, true_runs = verify_on_twin(twin, nominal, calibration.params, count, diagnostics)
    return errors, true_runs, make_result(session, calibration, nominal, pose_errors=errors)


def save_all(doc, out, data, twin, measured, nominal, calibration):
    """The folder ``out`` made, the report and campaign files
    (:func:`.twin_demo.write_demo_files`) and the document as ``out/calibration.FCStd``
    written in it, all new or none; the document is closed. Returns ``(report page,
    document path)``."""
    make_folder(out)
    fcstd = os.path.join(out, "calibration.FCStd")
    # Every file of the folder new, or (a write failed) every one as it was. The
    # document is saved under a fresh name, so that FreeCAD keeps no backup of the
    # previous demo's (calibration.FCStd1), and renamed with the rest.
    with all_or_none() as outputs:
        page = write_demo_files(out, data, twin, measured, nominal, calibration)
        outputs.stage(fcstd, lambda path: save.save_document(doc, path))
    FreeCAD.closeDocument(doc.Name)
    return page, fcstd
