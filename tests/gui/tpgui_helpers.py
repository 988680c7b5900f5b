"""Shared helpers of the GUI tests (not a test module: its name does not match tp_gui_*)."""
import os
import time

import FreeCADGui as Gui
from PySide import QtCore, QtGui

SHOTS = os.environ.get("TP_SCREENSHOTS", os.path.abspath("build/screenshots"))


def events(rounds=3):
    for _ in range(rounds):
        QtGui.QApplication.processEvents()


def wait_until(predicate, timeout=30.0, step=0.02):
    """Process events until ``predicate()`` is true; False after ``timeout`` seconds."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        QtGui.QApplication.processEvents(QtCore.QEventLoop.AllEvents, 50)
        if predicate():
            return True
        time.sleep(step)
    return predicate()


def widen_combo_view(width=420):
    """Give the Combo View (model tree and task panels) a usable width under Xvfb."""
    window = Gui.getMainWindow()
    docks = [d for d in window.findChildren(QtGui.QDockWidget) if d.objectName() == "Combo View"]
    if docks:
        window.resizeDocks(docks, [width], QtCore.Qt.Horizontal)
    events()


def save_panel(form, name):
    """Screenshot of the task panel holding ``form`` (the whole task view, as a user sees it)."""
    os.makedirs(SHOTS, exist_ok=True)
    docks = [d for d in Gui.getMainWindow().findChildren(QtGui.QDockWidget)
             if d.isVisible() and d.isAncestorOf(form)]
    target = docks[0] if docks else form
    path = os.path.join(SHOTS, name)
    target.grab().save(path)
    return path


def save_view(name, width=900, height=700):
    os.makedirs(SHOTS, exist_ok=True)
    view = Gui.activeDocument().activeView()
    Gui.updateGui()
    path = os.path.join(SHOTS, name)
    view.saveImage(path, width, height, "White")
    return path


def save_combo_view(name):
    """Screenshot of the Combo View dock (the task panel shown, whoever opened it)."""
    os.makedirs(SHOTS, exist_ok=True)
    docks = [d for d in Gui.getMainWindow().findChildren(QtGui.QDockWidget)
             if d.objectName() == "Combo View"]
    path = os.path.join(SHOTS, name)
    docks[0].grab().save(path)
    return path
