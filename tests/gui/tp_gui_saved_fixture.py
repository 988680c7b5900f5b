"""The GUI opens a document saved by an earlier version with its view providers.

tests/document/data/threeplanes_v1.FCStd (scripts/make_document_fixture.py)
names each view provider by the module and class it had when saved
(threeplanes_v1.json): those names must keep importing after code moves, and
the objects must draw and show their icons as before.
"""
import os
import unittest

from tpgui_helpers import SavedFixtureCase


class TestSavedFixtureInTheGui(SavedFixtureCase, unittest.TestCase):
    fixture = "threeplanes_v1"

    def test_view_providers_come_back_with_their_classes_and_icons(self):
        for name, entry in self.saved.items():
            view = self.doc.getObject(name).ViewObject
            with self.subTest(object=name):
                self.assertEqual(type(view.Proxy).__name__, entry["view_provider"][1])
                icon = view.Proxy.getIcon()
                self.assertTrue(os.path.isfile(icon), icon)
                self.assertTrue(os.path.basename(icon).startswith("ThreePlanes"), icon)

    def test_session_and_planes_draw_their_frames(self):
        session = self.doc.getObject("Session").ViewObject.Proxy
        self.assertEqual(len(session.frames()), 13)
        self.assertIsNotNone(self.doc.getObject("Planes").ViewObject.Proxy.triad)


if __name__ == "__main__":
    unittest.main()
