"""The panels' .ui forms: every one loads, and a widget is found by name even when the
binding holds a wrapper of another type at its address (gui/forms.find_widget)."""
import os
import unittest

from PySide import QtCore, QtGui

from tpgui_helpers import events


class TestForms(unittest.TestCase):
    def test_every_form_loads_with_its_object_name(self):
        from ThreePlanesWorkbench import resource_path
        from ThreePlanesWorkbench.gui.forms import load_form
        names = sorted(n[:-3] for n in os.listdir(resource_path("ui"))
                       if n.endswith(".ui") and n != "preferences.ui")  # a preference page
        self.assertLessEqual({"calibrate", "drive_robot", "import_points", "pick_planes",
                              "robot_cmm", "robot_definition", "verify"}, set(names))
        for name in names:
            form = load_form(name)
            self.assertIsInstance(form, QtGui.QWidget, name)
            self.assertTrue(form.objectName(), name)
            self.assertTrue(form.windowTitle(), name)

    def test_a_widget_wrapped_as_another_type_is_found_and_wrapped_again(self):
        from ThreePlanesWorkbench.gui.forms import find_widget, load_form, shiboken
        form = load_form("calibrate")
        label = form.findChild(QtGui.QLabel, "warnings")
        address = shiboken.getCppPointer(label)[0]
        # What a stale wrapper does: drop the label's own wrapper and register one of
        # a base type for its address (as one left from a deleted QWidget there would be).
        shiboken.invalidate(label)
        stale = shiboken.wrapInstance(address, QtGui.QWidget)
        self.assertIsNone(form.findChild(QtGui.QLabel, "warnings"))  # findChild misses it
        found = find_widget(form, QtGui.QLabel, "warnings")
        self.assertIsInstance(found, QtGui.QLabel)
        self.assertEqual(shiboken.getCppPointer(found)[0], address)
        found.setText("found")  # the wrapper works
        self.assertEqual(found.text(), "found")
        self.assertFalse(shiboken.isValid(stale))
        # A name the form does not have, or a widget of another kind, is an error.
        with self.assertRaisesRegex(LookupError, "Calibrate has no QLabel nothing"):
            find_widget(form, QtGui.QLabel, "nothing")
        with self.assertRaisesRegex(LookupError, "no QPushButton warnings .found: QLabel"):
            find_widget(form, QtGui.QPushButton, "warnings")
        form.deleteLater()
        events()

    def test_loading_a_form_frees_the_wrappers_closed_panels_hold_in_cycles(self):
        import gc
        import weakref
        from ThreePlanesWorkbench.gui.forms import load_form

        class ClosedPanel:
            """A closed panel that names itself (as its lambdas and helpers do): a cycle."""

        panel = ClosedPanel()
        panel.form = QtGui.QWidget()
        panel.label = QtGui.QLabel(panel.form)
        panel.cycle = panel
        held = weakref.ref(panel.label)
        gc.disable()  # no collection behind the test's back
        try:
            del panel
            self.assertIsNotNone(held())  # only the cycle holds the old wrapper
            form = load_form("calibrate")
            self.assertIsNone(held())  # the loader ran after the cycle was collected
        finally:
            gc.enable()
        form.deleteLater()
        events()
