"""Steps named for what they do and Results marked when they go stale.

A step refused before its first change must not leave FreeCAD's active transaction
open: the next change (a calibration) would join it under the refused step's name,
and undoing "Add the recorded poses" would remove the calibration. A Result whose
session's measurements are replaced is marked stale, and Undo unmarks it.
"""
import unittest

import FreeCAD
import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.document import (calibrate_session, changes, make_measurements,
                                           make_result, make_session)
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from tp_docfixtures import new_document


class TestSteps(unittest.TestCase):
    def setUp(self):
        self.twin = make_twin(seed=7)
        self.h = self.twin.calibration_motors(20, rng=np.random.default_rng(2))
        self.doc = new_document(self, "Steps")
        self.session = make_session.make_session(self.doc, self.twin.nominal, method="seed")
        make_measurements.import_measurements(self.session, self.twin.measure(self.h),
                                              (np.arange(len(self.h)), self.h))

    def test_a_refused_step_leaves_no_transaction_for_the_next_to_join(self):
        with self.assertRaises(InputError) as refused:
            with changes.transaction(self.doc, "Add 21 recorded poses to Session"):
                make_measurements.import_measurements(
                    self.session, self.twin.measure(self.h), (np.arange(len(self.h)), self.h),
                    replace=False)
        self.assertIsNone(FreeCAD.getActiveTransaction())
        # Said once, every clashing pose counted, and what to do about it.
        self.assertEqual(str(refused.exception),
                         "Session: already has the 21 poses 0-20 being added: number the new "
                         "poses after 20, or replace the measurements")
        calibrate_session.calibrate_session(self.session)
        self.assertEqual(self.doc.UndoNames[0], "Calibration result")

    def test_replaced_measurements_mark_the_results_stale_and_undo_unmarks_them(self):
        result = calibrate_session.calibrate_session(self.session)
        self.assertEqual(result.StaleBecause, "")
        make_measurements.import_measurements(self.session, self.twin.measure(self.h),
                                              (np.arange(len(self.h)), self.h))
        self.assertIn("replaced by 21 poses", result.StaleBecause)
        self.assertTrue(result.Label.endswith(make_result.STALE_SUFFIX))
        self.doc.undo()
        self.assertEqual((result.StaleBecause, result.Label), ("", "Result"))


if __name__ == "__main__":
    unittest.main()
