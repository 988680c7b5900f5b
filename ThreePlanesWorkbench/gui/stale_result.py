"""A stale Result (its session's measurements replaced since it was calibrated) is named
before it is exported or verified, and used only when the user goes on."""

import FreeCADGui
from PySide import QtGui

from ThreePlanesWorkbench.document.make_result import STALE_SUFFIX


def plain_label(result):
    """The Result's label without its " (stale)" mark (the message says it is stale)."""
    label = result.Label
    return label[:-len(STALE_SUFFIX)] if label.endswith(STALE_SUFFIX) else label


def confirm_stale(result, doing):
    """True to go on ``doing`` ("Export", "Verify") ``result``. A stale Result (its
    ``StaleBecause`` says why) asks first, Cancel being the default: its parameters come
    from measurements its session no longer holds."""
    reason = getattr(result, "StaleBecause", "")
    if not reason:
        return True
    box = QtGui.QMessageBox(FreeCADGui.getMainWindow())
    box.setIcon(QtGui.QMessageBox.Warning)
    box.setWindowTitle(f"{doing} a stale Result?")
    name = plain_label(result)
    box.setText(f"{name} is stale: {reason}. Its parameters were identified from "
                f"measurements the session no longer holds; calibrate again to use the "
                f"new ones. {doing} {name} anyway?")
    go = box.addButton(f"{doing} anyway", QtGui.QMessageBox.AcceptRole)
    cancel = box.addButton(QtGui.QMessageBox.Cancel)
    box.setDefaultButton(cancel)
    box.exec_()
    return box.clickedButton() is go
