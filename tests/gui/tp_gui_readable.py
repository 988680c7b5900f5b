"""Selecting a session or a Result shows readable properties in the property editor, not
their JSON stores (hidden: nobody reads or edits raw JSON there); the Result's Table I and
Table II spreadsheets show every text whole."""
import os
import unittest

import FreeCADGui as Gui
from PySide import QtGui

from tpgui_helpers import SHOTS, NarrowPanelCase, events, wait_until


def property_editors():
    """FreeCAD's property editors (a QTreeView each: the data and the view tabs)."""
    return [w for w in Gui.getMainWindow().findChildren(QtGui.QTreeView)
            if w.metaObject().className() == "Gui::PropertyEditor::PropertyEditor"]


def shown_names(editor):
    """The property names an editor lists (its groups' rows), as FreeCAD writes them."""
    model, names = editor.model(), []
    for g in range(model.rowCount()):
        group = model.index(g, 0)
        for r in range(model.rowCount(group)):
            names.append(model.data(model.index(r, 0, group)))
    return names


class TestReadableProperties(NarrowPanelCase, unittest.TestCase):
    folder_prefix = "tp-gui-readable-"
    document_name = "TpReadable"

    def test_session_and_result_show_words_not_json(self):
        from ThreePlanesWorkbench.document import (calibrate_session, make_measurements,
                                                   make_session)
        campaign = self.write_campaign(os.path.join(self.folder, "campaign"), 12)
        session = make_session.make_session(self.doc, self.twin.nominal, nominal_source="twin")
        make_measurements.import_files(session, os.path.join(campaign, "points.csv"),
                                       os.path.join(campaign, "motors.csv"))
        result = calibrate_session.calibrate_session(session)
        combo = Gui.getMainWindow().findChild(QtGui.QDockWidget, "Combo View")
        for obj, readable in ((session, "Nominal Parameters"),
                              (result, "Identified Parameters")):
            Gui.Selection.clearSelection()
            Gui.Selection.addSelection(obj)
            # the editor follows the selection from a timer
            wait_until(lambda: readable in [n for e in property_editors()
                                            for n in shown_names(e)], timeout=5)
            names = [n for e in property_editors() for n in shown_names(e)]
            self.assertIn(readable, names)
            self.assertFalse([n for n in names if n.endswith("Json")], names)
            for editor in property_editors():  # and no value shown is JSON
                model = editor.model()
                for g in range(model.rowCount()):
                    group = model.index(g, 0)
                    for r in range(model.rowCount(group)):
                        value = str(model.data(model.index(r, 1, group)) or "")
                        self.assertFalse(value.lstrip().startswith("{"), value[:60])
            if combo is not None:
                combo.grab().save(os.path.join(SHOTS, f"properties-{obj.Name}.png"))


    def test_table_sheets_show_every_text_whole(self):
        from ThreePlanesWorkbench.document import (calibrate_session, make_measurements,
                                                   make_session)
        campaign = self.write_campaign(os.path.join(self.folder, "sheets"), 12)
        session = make_session.make_session(self.doc, self.twin.nominal, nominal_source="twin")
        make_measurements.import_files(session, os.path.join(campaign, "points.csv"),
                                       os.path.join(campaign, "motors.csv"))
        result = calibrate_session.calibrate_session(session)
        for sheet in (result.TableI, result.TableII):
            sheet.ViewObject.doubleClicked()  # opens its view, as a double-click in the tree
            events(10)
            view = Gui.getMainWindow().findChild(QtGui.QMdiArea).activeSubWindow()
            table = view.findChild(QtGui.QTableView)
            model, metrics = table.model(), QtGui.QFontMetrics(table.font())
            cut = []
            for r in range(min(model.rowCount(), 70)):
                for c in range(min(model.columnCount(), 8)):
                    text = model.data(model.index(r, c))
                    if not text or table.columnSpan(r, c) > 1:
                        continue
                    # the text's advance and the cell's margins (3 px a side)
                    if metrics.horizontalAdvance(str(text)) + 6 > table.columnWidth(c):
                        cut.append((r + 1, c, text, table.columnWidth(c)))
            self.assertEqual(cut, [], sheet.Label)
            view.grab().save(os.path.join(SHOTS, f"sheet-{sheet.Name}.png"))
            view.close()
            events()


if __name__ == "__main__":
    unittest.main()
