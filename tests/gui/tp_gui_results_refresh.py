"""An open results view follows its Result's Verifications: one added (as the Verify
command adds it), undone, redone or deleted shows in the same view at once, on the tab
the user was reading, without showing the Result again.

The Result is a 12-pose calibration of the digital twin's campaign; the verification
runs are the twin driven to 8 desired poses with the nominal and with the Result.
"""
import os
import unittest

from tpgui_helpers import SHOTS, NarrowPanelCase, events


class TestResultsViewRefresh(NarrowPanelCase, unittest.TestCase):
    folder_prefix = "tp-gui-refresh-"
    document_name = "TpResultsRefresh"

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.campaign = cls.write_campaign(os.path.join(cls.folder, "campaign"), 12)

    def tearDown(self):
        from ThreePlanesWorkbench.gui.results_tabs import close_views
        close_views(lambda view: True)
        events()
        super().tearDown()

    def test_a_verification_added_later_shows_in_the_open_view(self):
        from ThreePlanesWorkbench.document import (calibrate_session, make_measurements,
                                                   make_session)
        from ThreePlanesWorkbench.document.make_verification import make_verification
        from ThreePlanesWorkbench.gui.results_tabs import open_views, show_result
        from ThreePlanesWorkbench.gui.results_view import TAB_NAMES
        session = make_session.make_session(self.doc, self.twin.nominal, nominal_source="twin")
        make_measurements.import_files(session, os.path.join(self.campaign, "points.csv"),
                                       os.path.join(self.campaign, "motors.csv"))
        result = calibrate_session.calibrate_session(session)
        view = show_result(result)
        view.tabs.setCurrentIndex(TAB_NAMES.index("Table II: pose errors"))
        events()
        self.assertEqual(view.verification_tables, [])
        fit_table = view.table_two
        desired, before, after = self.verification_runs(result)
        verification = make_verification(result, desired, before, after)
        events()
        # The same view (no second tab), on the same tab, now with the verification's
        # Table II, its numbers those the Verification keeps.
        self.assertEqual(open_views(), [view])
        self.assertEqual(view.tabs.currentIndex(), TAB_NAMES.index("Table II: pose errors"))
        self.assertIsNot(view.table_two, fit_table)  # laid out again
        self.assertEqual(len(view.verification_tables), 1)
        table = view.verification_tables[0]
        self.assertEqual(table.horizontalHeaderItem(3).text(), "post-calibration")
        self.assertEqual([float(table.item(r, 3).text()) for r in range(6)],
                         [round(v, 4) for v in verification.RmsAfter])
        os.makedirs(SHOTS, exist_ok=True)
        view.subwindow.showMaximized()
        events()
        view.grab().save(os.path.join(SHOTS, "results-view-refreshed-verification.png"))
        # Undone, redone, deleted: the view follows each.
        name = verification.Name
        self.doc.undo()
        events()
        self.assertIsNone(self.doc.getObject(name))
        self.assertEqual(view.verification_tables, [])
        self.doc.redo()
        events()
        self.assertEqual(len(view.verification_tables), 1)
        self.assertIsNotNone(self.doc.getObject(name))
        self.doc.removeObject(name)
        events()
        self.assertEqual(view.verification_tables, [])
        self.assertEqual(open_views(), [view])


if __name__ == "__main__":
    unittest.main()
