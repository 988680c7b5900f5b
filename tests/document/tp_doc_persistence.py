"""Save and reopen: every object and value comes back, with and without the workbench."""
import json
import os
import shutil
import subprocess
import tempfile
import textwrap
import unittest

import FreeCAD
import numpy as np

from ThreePlanesWorkbench.document import (calibrate_session, kinds, make_measurements,
                                           make_session, result_report_data)
from ThreePlanesWorkbench.document.kinds import kind_of
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from tp_docfixtures import new_document, placement_matrix, robot_with_planes

KINDS = ("ThreePlanes::Planes", "ThreePlanes::Session", "ThreePlanes::Measurement",
         "ThreePlanes::Result")


def _values(doc):
    """Every ThreePlanes property value of ``doc`` in comparable form, by object name."""
    out = {}
    for obj in doc.Objects:
        if kind_of(obj) is None and obj.TypeId != "Spreadsheet::Sheet":
            continue
        props = {}
        names = obj.PropertiesList if kind_of(obj) else ["Label"]  # sheets: label and cells
        for name in names:
            if name in ("ExpressionEngine", "Label2", "Visibility", "cells"):
                continue
            value = getattr(obj, name)
            if name == "Proxy":
                value = kind_of(obj)
            if isinstance(value, FreeCAD.Placement):
                value = placement_matrix(value).round(12).tolist()
            elif isinstance(value, FreeCAD.Vector):
                value = tuple(value)
            elif isinstance(value, list) and value and isinstance(value[0], FreeCAD.Vector):
                value = [tuple(v) for v in value]
            elif isinstance(value, FreeCAD.DocumentObject):
                value = value.Name
            elif isinstance(value, tuple) and len(value) == 2 and isinstance(
                    value[0], FreeCAD.DocumentObject) and isinstance(value[1], (list, tuple)):
                value = (value[0].Name, list(value[1]))  # a link to sub-elements
            elif isinstance(value, (list, tuple)) and value and isinstance(
                    value[0], FreeCAD.DocumentObject):
                value = [v.Name for v in value]
            elif hasattr(value, "Value"):
                value = value.Value
            props[name] = value
        if obj.TypeId == "Spreadsheet::Sheet":
            props["cells"] = [obj.get(a) for a in ("A1", "B2", "C2", "D2", "D7")]
        out[obj.Name] = props
    return out


def _assert_same(test, got, expected, what):
    """Equal, floats to 15 significant digits (FreeCAD writes 16 of them)."""
    if isinstance(expected, float):
        test.assertAlmostEqual(got, expected, delta=1e-14 * max(1.0, abs(expected)), msg=what)
    elif isinstance(expected, (list, tuple)) and expected and not isinstance(expected, str):
        test.assertEqual(len(got), len(expected), what)
        for g, e in zip(got, expected):
            _assert_same(test, g, e, what)
    else:
        test.assertEqual(got, expected, what)


def _assert_recomputes_as_saved(test, doc, saved, values=_values):
    """Planes and Measurements recomputed from their saved inputs give the saved outputs:
    each float to 9 decimal places, frames and relative poses to 1e-9 (``values(doc)``:
    the form ``saved`` is in)."""
    for obj in doc.Objects:
        if kind_of(obj) in ("ThreePlanes::Planes", "ThreePlanes::Measurement"):
            obj.touch()
    doc.recompute()
    again = values(doc)
    for name, props in saved.items():
        for prop, value in props.items():
            if isinstance(value, float):
                test.assertAlmostEqual(again[name][prop], value, places=9, msg=prop)
            elif prop in ("MeasuredFrame", "RelativePose", "NominalFrame"):
                np.testing.assert_allclose(again[name][prop], value, atol=1e-9)


def _full_document(test, path):
    doc = new_document(test, "Persist")
    twin = make_twin(seed=4)
    built, planes = robot_with_planes(doc, twin.nominal, dTb=twin.mTb)
    session = make_session.make_session(doc, twin.nominal, planes=planes, method="seed",
                                        plane_map="alpha=PLN_A,beta=PLN_B,gamma=PLN_C")
    h = twin.calibration_motors(10)
    make_measurements.import_measurements(session, twin.measure(h), (np.arange(len(h)), h))
    calibrate_session.calibrate_session(session)
    doc.saveAs(path)
    return doc


class TestSaveReopen(unittest.TestCase):
    def setUp(self):
        self.folder = tempfile.mkdtemp(prefix="tp-persist-")
        self.addCleanup(shutil.rmtree, self.folder)
        self.path = os.path.join(self.folder, "calibration.FCStd")

    def test_everything_comes_back_and_still_works(self):
        doc = _full_document(self, self.path)
        saved = _values(doc)
        self.assertEqual({kind_of(o) for o in doc.Objects} - {None}, set(KINDS))
        FreeCAD.closeDocument(doc.Name)

        doc = FreeCAD.openDocument(self.path)
        self.addCleanup(FreeCAD.closeDocument, doc.Name)
        reopened = _values(doc)
        self.assertEqual(sorted(reopened), sorted(saved))
        for name, props in saved.items():
            self.assertEqual(sorted(reopened[name]), sorted(props), name)
            for prop, value in props.items():
                _assert_same(self, reopened[name][prop], value, f"{name}.{prop}")
        for obj in doc.Objects:
            kind = kind_of(obj)
            if kind:
                self.assertEqual(obj.Proxy.__getstate__()["Type"], kind)
        # Recomputing everything from the saved inputs gives the saved outputs.
        _assert_recomputes_as_saved(self, doc, saved)
        # The report can be written again from the reopened Result alone.
        from ThreePlanesWorkbench.report.html import text_tables, write_report
        result = kinds.find(doc, "ThreePlanes::Result")[0]
        data = result_report_data.result_report_data(result)
        page = write_report(os.path.join(self.folder, "again"), data)
        text = open(page, encoding="utf-8").read()
        for b, a in zip(result.RmsBefore, result.RmsAfter):
            self.assertIn(f"<td>{b:.4f}</td><td>{a:.4f}</td>", text)
        self.assertIn(f"{result.RmsAfter[0]:.4f}", text_tables(data))
        # The reopened objects take new commands.
        session = kinds.find(doc, "ThreePlanes::Session")[0]
        result = calibrate_session.calibrate_session(session, label="Second")
        self.assertEqual(json.loads(result.ParametersJson)["links"],
                         json.loads(kinds.find(doc, "ThreePlanes::Result")[0]
                                    .ParametersJson)["links"])

    def test_a_freecad_without_the_workbench_reads_the_parameters(self):
        doc = _full_document(self, self.path)
        expected = json.loads(kinds.find(doc, "ThreePlanes::Result")[0].ParametersJson)
        rms_after = list(kinds.find(doc, "ThreePlanes::Result")[0].RmsAfter)
        FreeCAD.closeDocument(doc.Name)

        # A bare HOME (no Mod link) and a folder outside the checkout: no workbench.
        home = os.path.join(self.folder, "bare-home")
        os.makedirs(home)
        script = os.path.join(self.folder, "read_result.py")
        with open(script, "w") as f:
            f.write(textwrap.dedent("""\
                import json, os
                import FreeCAD
                try:
                    import ThreePlanesWorkbench
                    workbench = True
                except ImportError:
                    workbench = False
                doc = FreeCAD.openDocument(os.environ["TP_FILE"])
                results = [o for o in doc.Objects if "ParametersJson" in o.PropertiesList]
                out = {"workbench": workbench, "count": len(results),
                       "parameters": json.loads(results[0].ParametersJson),
                       "rms_after": list(results[0].RmsAfter),
                       "sheet": doc.getObjectsByLabel("Result Table II")[0].get("D2")}
                print("RESULT:" + json.dumps(out), flush=True)
                """))
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
        env.update(HOME=home, TP_FILE=self.path)
        run = subprocess.run(["freecadcmd", script], cwd=self.folder, env=env,
                             capture_output=True, text=True, timeout=120)
        lines = [ln for ln in run.stdout.splitlines() if ln.startswith("RESULT:")]
        self.assertEqual(len(lines), 1, run.stdout + run.stderr)
        out = json.loads(lines[0][len("RESULT:"):])
        self.assertFalse(out["workbench"])
        self.assertEqual(out["count"], 1)
        self.assertEqual(out["parameters"], expected)
        self.assertEqual(out["rms_after"], rms_after)
        # Sheet cells are saved as text with 15-16 significant digits.
        self.assertAlmostEqual(out["sheet"], rms_after[0], delta=1e-14 * abs(rms_after[0]))


if __name__ == "__main__":
    unittest.main()
