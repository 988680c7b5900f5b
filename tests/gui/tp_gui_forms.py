"""The panels' .ui forms: every one loads, and a widget is found by name even when the
binding holds a wrapper of another type at its address (gui/forms.find_widget)."""
import os
import unittest

from PySide import QtGui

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

    def test_a_form_loaded_with_a_stale_wrapper_is_loaded_again(self):
        import FreeCADGui
        from ThreePlanesWorkbench.gui import forms
        real_load = FreeCADGui.PySideUic.loadUi
        loads, stale = [], []

        def load_spoiled_once(path):
            form = real_load(path)
            loads.append(form)
            if len(loads) == 1:  # what a stale wrapper at the label's address does
                label = form.findChild(QtGui.QLabel, "warnings")
                address = forms.shiboken.getCppPointer(label)[0]
                forms.shiboken.invalidate(label)
                stale.append(forms.shiboken.wrapInstance(address, QtGui.QWidget))
            return form
        FreeCADGui.PySideUic.loadUi = load_spoiled_once
        try:
            form = forms.load_form("calibrate")
        finally:
            FreeCADGui.PySideUic.loadUi = real_load
        # A second load may meet a real stale wrapper left by an earlier test and load a
        # third time; what matters is that every spoiled load is kept and the last is clean.
        self.assertGreaterEqual(len(loads), 2)
        self.assertIs(loads[-1], form)
        kept = forms._SPOILED_FORMS[-(len(loads) - 1):]
        self.assertEqual([id(f) for f in kept], [id(f) for f in loads[:-1]])  # addresses stay taken
        self.assertEqual(forms.spoiled_widgets(form, forms.widget_names(
            forms.resource_path("ui", "calibrate.ui"))), [])
        self.assertIsInstance(form.findChild(QtGui.QLabel, "warnings"), QtGui.QLabel)
        self.assertEqual(forms.spoiled_widgets(loads[0], ["Calibrate", "warnings"]),
                         ["warnings"])
        form.deleteLater()
        events()
