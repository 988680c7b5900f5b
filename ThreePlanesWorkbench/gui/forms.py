"""The panels' forms: ``resources/ui/<name>.ui`` loaded as Draft's task panels load theirs,
and their widgets found by object name."""

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui

from ThreePlanesWorkbench import resource_path

# The binding's own module (Qt 5: shiboken2, FreeCAD 0.20; Qt 6: shiboken6), for
# find_widget's repair of a stale wrapper.
if QtCore.qVersion().startswith("5."):
    import shiboken2 as shiboken
else:
    import shiboken6 as shiboken


def load_form(name):
    """The widget of ``resources/ui/<name>.ui``, loaded with ``FreeCADGui.PySideUic.loadUi``
    (FreeCAD 0.20 and 1.0).

    The loader gives the form's own layout the margins of a window (11 px in Qt's
    styles) although the task view shows it as a child, whose margins are the style's
    child margins (9 px), as a form built in code gets: those 4 px are kept for the
    264 px Combo View. Margins a ``.ui`` file sets itself (0 for the robot panel) stay.
    """
    form = FreeCADGui.PySideUic.loadUi(resource_path("ui", f"{name}.ui"))
    layout = form.layout()
    if layout is None:
        return form
    # The style's margin for the form while it is a window (not yet in the task view);
    # PM_LayoutLeftMargin, not Qt 5's PM_DefaultTopLevelMargin that Qt 6 dropped.
    window = form.style().pixelMetric(QtGui.QStyle.PM_LayoutLeftMargin, None, form)
    margins = layout.contentsMargins()
    if {margins.left(), margins.top(), margins.right(), margins.bottom()} == {window}:
        layout.setContentsMargins(-1, -1, -1, -1)  # negative: the style's, when shown
    return form


def find_widget(form, kind, name):
    """The child ``name`` of ``form``, a ``kind`` (e.g. ``QtGui.QLabel``); LookupError when
    the form has none.

    ``findChild`` compares the Python wrapper's type, not the widget's: a widget the
    loader made in C++ at the address of a deleted object whose wrapper the binding
    still holds (seen once in about a hundred panels opened by the GUI tests) answers
    with that old wrapper's type and is not found. Such a wrapper is dropped
    (``shiboken.invalidate``) and the widget looked up again, which wraps it anew.
    """
    widget = form.findChild(kind, name)
    if widget is not None:
        return widget
    other = form.findChild(QtCore.QObject, name)
    if other is not None and other.inherits(kind.staticMetaObject.className()):
        FreeCAD.Console.PrintLog(f"ThreePlanes: {name} of {form.objectName()} was wrapped as "
                                 f"{type(other).__name__}, a wrapper left from a deleted "
                                 f"object: wrapped again\n")
        shiboken.invalidate(other)
        widget = form.findChild(kind, name)
        if widget is not None:
            return widget
    raise LookupError(f"{form.objectName()} has no {kind.__name__} {name} (found: "
                      f"{type(other).__name__ if other is not None else 'nothing'})")


def finder(form):
    """``find(kind, name)``: :func:`find_widget` on ``form``."""
    return lambda kind, name: find_widget(form, kind, name)
