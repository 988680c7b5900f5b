"""The GUI opens a document saved by an earlier version with its view providers.

tests/document/data/threeplanes_v1.FCStd (scripts/make_document_fixture.py)
names each view provider by the module and class it had when saved
(threeplanes_v1.json): those names must keep importing after code moves, and
the objects must draw and show their icons as before.
"""
import json
import os
import shutil
import tempfile
import unittest

import FreeCAD
import FreeCADGui as Gui

from tpgui_helpers import events

DATA = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                    "document", "data")


class TestSavedFixtureInTheGui(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        Gui.activateWorkbench("ThreePlanesWorkbench")
        with open(os.path.join(DATA, "threeplanes_v1.json")) as f:
            cls.saved = json.load(f)
        cls.folder = tempfile.mkdtemp(prefix="tp-fixture-gui-")
        path = os.path.join(cls.folder, "fixture.FCStd")
        shutil.copy(os.path.join(DATA, "threeplanes_v1.FCStd"), path)
        cls.doc = FreeCAD.openDocument(path)
        events()

    @classmethod
    def tearDownClass(cls):
        FreeCAD.closeDocument(cls.doc.Name)
        shutil.rmtree(cls.folder)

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
