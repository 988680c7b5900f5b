"""A document saved by one FreeCAD version opens in another with its results.

Run by ``make test-debian13`` (scripts/debian13-root.sh) across FreeCAD 0.20 on this
machine and FreeCAD 1.0 in the Debian 13 root: each version saves a calibrated
document, with its values as JSON beside it, into ``TP_CROSS_SAVE_DIR``; the other
version opens every document of ``TP_CROSS_OPEN_DIR`` saved by another version and
finds every value, recomputes the same results from the saved inputs, and writes the
report again. In a plain ``make test`` (one version only) both tests are skipped.
"""
import glob
import json
import os
import shutil
import tempfile
import unittest

import FreeCAD
import numpy as np

from ThreePlanesWorkbench.document import calibrate_session, kinds, result_report_data
from ThreePlanesWorkbench.document.kinds import kind_of
from tp_doc_persistence import (KINDS, _assert_recomputes_as_saved, _assert_same,
                                _full_document, _values)

SAVE_DIR = os.environ.get("TP_CROSS_SAVE_DIR")
OPEN_DIR = os.environ.get("TP_CROSS_OPEN_DIR")
VERSION = ".".join(FreeCAD.Version()[:2])


def _plain(value):
    """``value`` as JSON gives it back (tuples are lists)."""
    return json.loads(json.dumps(value))


class TestAcrossFreeCADVersions(unittest.TestCase):
    @unittest.skipUnless(SAVE_DIR, "TP_CROSS_SAVE_DIR unset: run by make test-debian13")
    def test_save_a_calibrated_document_for_the_other_version(self):
        os.makedirs(SAVE_DIR, exist_ok=True)
        path = os.path.join(SAVE_DIR, f"calibration-freecad-{VERSION}.FCStd")
        doc = _full_document(self, path)
        values = {"freecad": FreeCAD.Version()[:3], "values": _plain(_values(doc))}
        with open(path + ".json", "w", encoding="utf-8") as f:
            json.dump(values, f)
        FreeCAD.closeDocument(doc.Name)
        self.assertTrue(os.path.getsize(path) > 1000, path)

    @unittest.skipUnless(OPEN_DIR, "TP_CROSS_OPEN_DIR unset: run by make test-debian13")
    def test_open_the_documents_another_version_saved(self):
        paths = [p for p in sorted(glob.glob(os.path.join(OPEN_DIR, "*.FCStd")))
                 if not p.endswith(f"-{VERSION}.FCStd")]
        self.assertTrue(paths, f"no document of another FreeCAD version in {OPEN_DIR}")
        for path in paths:
            with self.subTest(document=os.path.basename(path)):
                self._check(path)

    def _check(self, path):
        with open(path + ".json", encoding="utf-8") as f:
            saved = json.load(f)["values"]
        doc = FreeCAD.openDocument(path)
        self.addCleanup(FreeCAD.closeDocument, doc.Name)
        self.assertEqual({kind_of(o) for o in doc.Objects} - {None}, set(KINDS))
        reopened = _plain(_values(doc))
        self.assertEqual(sorted(reopened), sorted(saved))
        for name, props in saved.items():
            for prop, value in props.items():
                self.assertIn(prop, reopened[name], f"{name}.{prop}")
                _assert_same(self, reopened[name][prop], value, f"{name}.{prop}")
        # This version computes the same results from the saved inputs.
        _assert_recomputes_as_saved(self, doc, saved, lambda d: _plain(_values(d)))
        # The report from the reopened Result, and a new calibration of its session.
        from ThreePlanesWorkbench.report.html import write_report
        result = kinds.find(doc, "ThreePlanes::Result")[0]
        folder = tempfile.mkdtemp(prefix="tp-crossversion-")
        self.addCleanup(shutil.rmtree, folder)
        page = write_report(os.path.join(folder, "report"),
                            result_report_data.result_report_data(result))
        text = open(page, encoding="utf-8").read()
        for before, after in zip(result.RmsBefore, result.RmsAfter):
            self.assertIn(f"<td>{before:.4f}</td><td>{after:.4f}</td>", text)
        # The fit starts from frames recomputed here, equal to the saved ones to about
        # 1e-12 mm: it lands within 1e-6 (mm; the axes' unit components, 0.1 um over a
        # 100 mm link) of the saved result, a thousandth of the CMM's 1 um noise
        # (measured: 2e-8 mm apart, from 0.20 to 1.0 and back).
        session = kinds.find(doc, "ThreePlanes::Session")[0]
        second = calibrate_session.calibrate_session(session, label="Second")
        links = [json.loads(r.ParametersJson)["links"] for r in (second, result)]
        self.assertEqual([sorted(link) for link in links[0]],
                         [sorted(link) for link in links[1]])
        np.testing.assert_allclose(_numbers(links[0]), _numbers(links[1]), rtol=0, atol=1e-6)


def _numbers(value):
    """The numbers of a JSON value (lists and dicts, keys in order), flattened."""
    if isinstance(value, dict):
        return [x for key in sorted(value) for x in _numbers(value[key])]
    if isinstance(value, list):
        return [x for item in value for x in _numbers(item)]
    return [float(value)]


if __name__ == "__main__":
    unittest.main()
