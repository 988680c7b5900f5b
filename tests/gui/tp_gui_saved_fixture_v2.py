"""The GUI opens a document saved by today's version with every view provider and overlay.

tests/document/data/threeplanes_v2.FCStd (scripts/make_document_fixture.py) names
each view provider by today's module and class (threeplanes_v2.json), the Robot's
RobotViewProvider and the Verification's among them: each object must come back
with that class and its icon, and the overlays must draw again: the Planes' triad,
the Robot's six links, the Session's frames of its 10 poses with their legend, and
a shown pose's probe points and frame.
"""
import os
import unittest

import FreeCADGui as Gui

from tpgui_helpers import SavedFixtureCase, events, save_view

MEASURED_POSES = 10  # 9 and home


class TestSavedFixtureOfTodayInTheGui(SavedFixtureCase, unittest.TestCase):
    fixture = "threeplanes_v2"

    def test_view_providers_come_back_with_their_classes_and_icons(self):
        kinds = set()
        for name, entry in self.saved.items():
            view = self.doc.getObject(name).ViewObject
            with self.subTest(object=name):
                provider = type(view.Proxy)
                self.assertEqual([provider.__module__, provider.__name__],
                                 entry["view_provider"])
                icon = view.Proxy.getIcon()
                self.assertTrue(os.path.isfile(icon), icon)
                self.assertTrue(os.path.basename(icon).startswith("ThreePlanes"), icon)
                kinds.add(entry["kind"])
        self.assertEqual(len(kinds), 6)
        self.assertEqual(type(self.doc.getObject("Robot001").ViewObject.Proxy).__name__,
                         "RobotViewProvider")
        self.assertEqual(os.path.basename(
            self.doc.getObject("Verification").ViewObject.Proxy.getIcon()),
            "ThreePlanes_Verification.svg")

    def test_overlays_draw_again(self):
        planes = self.doc.getObject("Planes").ViewObject.Proxy
        self.assertIsNotNone(planes.triad)
        robot = self.doc.getObject("Robot001").ViewObject.Proxy
        robot.refresh()
        self.assertEqual(len(robot._drawing.sketches), 6)
        self.assertTrue(all(s.state == "ok" for s in robot._drawing.sketches))
        self.assertGreater(robot.root.getNumChildren(), 0)
        session = self.doc.getObject("Session").ViewObject.Proxy
        self.assertEqual(len(session.frames()), MEASURED_POSES)
        self.assertEqual(len(session.triads), MEASURED_POSES)
        self.assertEqual(len(session.nominal_triads), MEASURED_POSES)
        self.assertTrue(session.triads.labelled)  # 10 pose numbers are few enough
        self.assertGreater(len(session._legend.lines), 0)
        pose = self.doc.getObject("Measurement003")
        pose.ViewObject.Visibility = True
        events()
        markers = pose.ViewObject.Proxy.markers
        self.assertEqual(sorted(markers), ["Alpha", "Beta", "Gamma"])
        for prefix, drawn in markers.items():
            self.assertEqual(len(drawn.points), len(getattr(pose, f"{prefix}Points")))
        self.assertIsNotNone(pose.ViewObject.Proxy.triad)
        Gui.SendMsgToActiveView("ViewFit")
        events()
        self.assertTrue(os.path.isfile(save_view("saved_fixture_v2.png")))


if __name__ == "__main__":
    unittest.main()
