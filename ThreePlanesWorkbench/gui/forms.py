"""The panels' forms: ``resources/ui/<name>.ui`` loaded as Draft's task panels load theirs,
and their widgets found by object name."""

import gc
import xml.etree.ElementTree as ElementTree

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


#: Loads of one form before giving up on stale wrappers (a reload puts the widgets at
#: other addresses: the spoiled form is kept, so its own stay taken).
LOAD_ATTEMPTS = 4
#: Forms loaded with a spoiled widget, kept so that no new widget takes their addresses.
_SPOILED_FORMS = []


def widget_names(path):
    """The object names of the form and its widgets in the ``.ui`` file ``path``."""
    return [w.get("name") for w in ElementTree.parse(path).getroot().iter("widget")
            if w.get("name")]


def spoiled_widgets(form, names):
    """Which of ``names`` (the form's own included) the binding cannot hand out as the
    widget it is: not found by name, "already deleted", or wrapped as another class."""
    spoiled = []
    for name in names:
        widget = form if form.objectName() == name else form.findChild(QtCore.QObject, name)
        try:
            good = (widget is not None and shiboken.isValid(widget)
                    and type(widget).__name__ == widget.metaObject().className())
        except RuntimeError:  # a wrapper whose object was deleted
            good = False
        if not good:
            spoiled.append(name)
    return spoiled


def load_form(name):
    """The widget of ``resources/ui/<name>.ui``, loaded with ``FreeCADGui.PySideUic.loadUi``
    (FreeCAD 0.20 and 1.0).

    The loader gives the form's own layout the margins of a window (11 px in Qt's
    styles) although the task view shows it as a child, whose margins are the style's
    child margins (9 px), as a form built in code gets: those 4 px are kept for the
    264 px Combo View. Margins a ``.ui`` file sets itself (0 for the robot panel) stay.
    """
    # A closed panel's widget wrappers are often held only by reference cycles (the panel,
    # its form's signal connections and lambdas that name the panel). Until the cyclic
    # collector frees them, the binding keeps each mapped to its widget's old address, and
    # a widget the loader makes at one of those addresses is handed that stale wrapper
    # (of another type, "already deleted", or one that is not a QObject at all, so the
    # widget cannot be found by name): seen in about one full GUI run in four. Collecting
    # first frees most; a form that still has a spoiled widget is kept (so its addresses
    # stay taken) and loaded again, which puts its widgets at other addresses.
    path = resource_path("ui", f"{name}.ui")
    names = widget_names(path)
    for _ in range(LOAD_ATTEMPTS):
        gc.collect()
        form = FreeCADGui.PySideUic.loadUi(path)
        spoiled = spoiled_widgets(form, names)
        if not spoiled:
            break
        FreeCAD.Console.PrintLog(f"ThreePlanes: {name}.ui loaded with stale wrappers for "
                                 f"{', '.join(spoiled)}: loaded again\n")
        _SPOILED_FORMS.append(form)
    else:
        raise LookupError(f"{name}.ui: the widgets {', '.join(spoiled)} cannot be reached "
                          f"after {LOAD_ATTEMPTS} loads (stale wrappers of the binding)")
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

    ``findChild`` answers with the wrapper the binding holds for the child's address: a
    widget the loader made in C++ at the address of a deleted object whose wrapper is
    still alive answers with that old wrapper, of the old type (and is then not found as
    ``kind``) or marked "already deleted". Such a wrapper is dropped
    (``shiboken.invalidate``) and the widget looked up again, which wraps it anew.
    """
    other = None
    for _ in range(3):  # one repair is enough; more would mean the binding is broken
        widget = form.findChild(kind, name)
        if widget is not None and shiboken.isValid(widget):
            return widget
        other = widget if widget is not None else form.findChild(QtCore.QObject, name)
        if other is None:
            break
        if shiboken.isValid(other) and not other.inherits(kind.__name__):
            break  # a live child of another kind: the form really has no such widget
        FreeCAD.Console.PrintLog(f"ThreePlanes: {name} of {form.objectName()} was wrapped by "
                                 f"a wrapper left from a deleted object: wrapped again\n")
        shiboken.invalidate(other)
    found = "nothing"
    if other is not None:
        found = type(other).__name__ if shiboken.isValid(other) else "a deleted object"
    raise LookupError(f"{form.objectName()} has no {kind.__name__} {name} (found: {found})")


def finder(form):
    """``find(kind, name)``: :func:`find_widget` on ``form``."""
    return lambda kind, name: find_widget(form, kind, name)
