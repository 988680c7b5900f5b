"""The panels' forms: ``resources/ui/<name>.ui`` loaded as Draft's task panels load theirs."""

import FreeCADGui
from PySide import QtGui

from ThreePlanesWorkbench import resource_path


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
