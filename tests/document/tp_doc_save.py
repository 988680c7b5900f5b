"""Documents saved headless open in FreeCAD's GUI with their objects and view providers."""
import os
import shutil
import stat
import subprocess
import tempfile
import textwrap
import unittest
import zipfile
from xml.etree import ElementTree

import FreeCAD

from ThreePlanesWorkbench.document.save import save_document
from tp_docfixtures import new_document, robot_with_planes


class TestSaveForTheGui(unittest.TestCase):
    def setUp(self):
        self.folder = tempfile.mkdtemp(prefix="tp-save-")
        self.addCleanup(shutil.rmtree, self.folder)
        self.path = os.path.join(self.folder, "robot.FCStd")
        doc = new_document(self, "SaveGui")
        robot_with_planes(doc)
        doc.getObjectsByLabel("Carriage3")[0].Visibility = False
        save_document(doc, self.path)
        self.names = [o.Name for o in doc.Objects]

    def test_view_data_lists_every_object(self):
        with zipfile.ZipFile(self.path) as z:
            names = z.namelist()
            root = ElementTree.fromstring(z.read("GuiDocument.xml"))
        self.assertEqual(names[0], "Document.xml")
        shown = {vp.get("name"): vp.find(".//Bool").get("value") == "true"
                 for vp in root.iter("ViewProvider")}
        self.assertEqual(sorted(shown), sorted(self.names))
        self.assertTrue(shown["EndEffector"] and shown["L1"] and shown["Planes"])
        self.assertFalse(shown["Origin"] or shown["X_Axis"] or shown["Carriage3"])
        self.assertFalse([n for n in os.listdir(self.folder) if n.startswith(".tmp-")])
        doc = FreeCAD.openDocument(self.path)  # still a valid document for the console
        self.addCleanup(FreeCAD.closeDocument, doc.Name)
        self.assertEqual(sorted(o.Name for o in doc.Objects), sorted(self.names))

    def test_file_has_ordinary_permissions(self):
        """0666 less the umask, like every other output (it was mkstemp's 0600)."""
        umask = os.umask(0o022)
        self.addCleanup(os.umask, umask)
        doc = new_document(self, "SaveMode")
        robot_with_planes(doc)
        path = os.path.join(self.folder, "mode.FCStd")
        save_document(doc, path)
        self.assertEqual(stat.S_IMODE(os.stat(path).st_mode), 0o644)

    def test_the_gui_shows_the_robot(self):
        script = os.path.join(self.folder, "visible.py")
        with open(script, "w") as f:
            f.write(textwrap.dedent(f"""\
                import os
                import FreeCAD
                doc = FreeCAD.openDocument({self.path!r})
                import sys
                out = sys.__stdout__  # FreeCAD's sys.stdout loses text at os._exit
                for name in ("EndEffector", "L1", "Origin", "Carriage3"):
                    print("VISIBLE", name, doc.getObject(name).ViewObject.Visibility, file=out)
                proxy = doc.getObject("Planes").ViewObject.Proxy
                print("PROXY", type(proxy).__module__, file=out)
                out.flush()
                os._exit(0)
                """))
        env = dict(os.environ, QTWEBENGINE_CHROMIUM_FLAGS="--no-sandbox")
        run = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 800x600x24", "freecad",
                              script], cwd=self.folder, env=env, capture_output=True,
                             text=True, timeout=180)
        seen = dict(line.split()[1:] for line in run.stdout.splitlines()
                    if line.startswith("VISIBLE"))
        self.assertEqual(seen, {"EndEffector": "True", "L1": "True", "Origin": "False",
                                "Carriage3": "False"}, run.stdout[-2000:] + run.stderr[-2000:])
        # The file has no view-provider proxies (no GUI saved it): the objects get the
        # workbench's view providers when the GUI opens it.
        proxy = [line.split()[1] for line in run.stdout.splitlines() if line.startswith("PROXY")]
        self.assertEqual(proxy, ["ThreePlanesWorkbench.gui.view_providers"])


if __name__ == "__main__":
    unittest.main()
