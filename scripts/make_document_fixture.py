"""Write tests/document/data/threeplanes_v2.FCStd: one object of every kind, saved by the GUI.

The fixture pins what a saved document holds today: FreeCAD stores
each proxy's and view provider's module and class name in the file, so a
document saved by this version must keep opening after the code moves
(tests/document/tp_doc_saved_fixture_v2.py and tests/gui/tp_gui_saved_fixture_v2.py
open it). Run it again only when the document's layout changes on purpose, and
then as a new version (v3) beside the older ones, which stay as they are:

    xvfb-run -a freecad scripts/make_document_fixture.py

Objects: the demo robot's CAD model, the Planes on its end-effector, the
Robot bound to the model by the naming convention (drawn by its RobotViewProvider),
a Session of the digital twin (seed 7) with 9 measured poses and home, its
seed-method Result with the Table I and II spreadsheets, and a Verification of
that Result: the twin driven to 3 desired poses with the nominal and with the
Result, measured, with its Table II. Few poses keep the file small. Beside the
file, ``threeplanes_v2.json`` lists, per object, its proxy's and view
provider's module and class as saved and the values the test compares.

``threeplanes_v1.FCStd`` (12 poses, no Verification, its Robot saved with the
base ViewProvider) was written by this script before the package moved into its
core and usecases layers (commit d0bf956, which saved it); it is kept to prove
that the old module paths still open, and cannot be written again by today's code.
"""

import json
import os
import sys
import tempfile

import FreeCAD

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

import numpy as np  # after the checkout is on sys.path, like the package

from ThreePlanesWorkbench.document import (calibrate_session, demo_model, make_measurements,
                                           make_planes, make_robot, make_session,
                                           robot_features)
from ThreePlanesWorkbench.document.make_verification import make_verification
from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.formats.tables import write_poses
from ThreePlanesWorkbench.usecases.simulated_campaign import write_simulated_campaign

DATA = os.path.join(ROOT, "tests", "document", "data")
NAME = "threeplanes_v2"
PATH = os.path.join(DATA, NAME + ".FCStd")
POSES = 9  # the seed method fits 9 parameters per link: more than 9 poses with home
VERIFIED_POSES = 3


def build(doc):
    twin = make_twin(seed=7)
    built = demo_model.build_robot(doc, twin.nominal, dTb=twin.mTb)
    ee, faces = built["end_effector"], built["faces"]
    planes = make_planes.make_planes(doc, *[(ee, faces[n]) for n in ("alpha", "beta", "gamma")])
    picks = robot_features.picks_from_naming_convention(doc, container=built["robot"])
    robot = make_robot.make_robot(doc, planes, picks)
    h = twin.calibration_motors(POSES)
    session = make_session.make_session(doc, twin.nominal, planes=planes, method="seed")
    make_measurements.import_measurements(session, twin.measure(h), (np.arange(len(h)), h))
    result = calibrate_session.calibrate_session(session)
    verification = verify(twin, result)
    return [planes, robot, session, result, verification]


def verify(twin, result):
    """A Verification of ``result``: the twin driven to random desired poses with the
    nominal and with the Result's parameters, each run measured with its home.

    Its input files are written in a temporary folder and named relative to it, so the
    Verification keeps short names (``desired.csv``, ``run-nominal/points.csv``) and
    not a temporary path of the machine that wrote the fixture."""
    identified = RobotParameters.from_dict(json.loads(result.ParametersJson), validate=False)
    desired = twin.random_poses(VERIFIED_POSES, rng=np.random.default_rng(11))
    here = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="tp-fixture-") as folder:
        os.chdir(folder)
        try:
            write_poses("desired.csv", range(1, VERIFIED_POSES + 1), desired)
            runs = {}
            for run, params in (("nominal", None), ("result", identified)):
                write_simulated_campaign(twin, f"run-{run}",
                                         np.vstack([np.zeros((1, 6)),
                                                    twin.motors_for(desired, params)]))
                runs[run] = [f"run-{run}/points.csv"]
            return make_verification(result, "desired.csv", runs["nominal"], runs["result"])
        finally:
            os.chdir(here)


def describe(doc):
    """Per ThreePlanes object: kind, proxy and view-provider classes, compared values."""
    out = {}
    for obj in doc.Objects:
        kind = getattr(getattr(obj, "Proxy", None), "Type", None)
        if not isinstance(kind, str) or not kind.startswith("ThreePlanes::"):
            continue
        entry = {"kind": kind, "label": obj.Label,
                 "proxy": [type(obj.Proxy).__module__, type(obj.Proxy).__name__]}
        view = obj.ViewObject.Proxy if obj.ViewObject is not None else None
        entry["view_provider"] = [type(view).__module__, type(view).__name__]
        values = {}
        for name in obj.PropertiesList:
            value = getattr(obj, name)
            if isinstance(value, (str, int, float, bool)) and name not in (
                    "Label2", "ExpressionEngine", "Visibility"):
                values[name] = value
            elif isinstance(value, FreeCAD.Placement):
                values[name] = [repr(float(v)) for v in value.toMatrix().A]
            elif isinstance(value, FreeCAD.Vector):
                values[name] = [repr(float(v)) for v in value]
            elif isinstance(value, list) and all(isinstance(v, (int, float)) for v in value):
                values[name] = [repr(float(v)) for v in value]
            elif isinstance(value, list) and value and isinstance(value[0], FreeCAD.Vector):
                values[name] = [[repr(float(c)) for c in v] for v in value]
            elif isinstance(value, list) and all(isinstance(v, str) for v in value):
                values[name] = value  # the readable summaries, the files read
        entry["values"] = values
        out[obj.Name] = entry
    return out


def main():
    doc = FreeCAD.newDocument("ThreePlanesFixture")
    build(doc)
    os.makedirs(DATA, exist_ok=True)
    doc.saveAs(PATH)
    if os.path.exists(PATH + "1"):
        os.remove(PATH + "1")  # FreeCAD's backup of the previous fixture
    with open(os.path.join(DATA, NAME + ".json"), "w") as f:
        json.dump(describe(doc), f, indent=1, sort_keys=True)
        f.write("\n")
    FreeCAD.Console.PrintMessage(f"wrote {PATH}\n")


try:
    main()
except BaseException:
    import traceback
    traceback.print_exc(file=sys.__stderr__)
    os._exit(1)
os._exit(0)  # FreeCAD's GUI would stay open otherwise
