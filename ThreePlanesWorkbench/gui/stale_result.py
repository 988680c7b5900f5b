"""A stale Result (its session's measurements replaced since it was calibrated) is named
before it is exported or verified, and used only when the user goes on."""

import FreeCADGui
from PySide import QtGui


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
    box.setText(f"{result.Label} is stale: {reason}. Its parameters were identified from "
                f"measurements the session no longer holds; calibrate again to use the "
                f"new ones. {doing} {result.Label} anyway?")
    go = box.addButton(f"{doing} anyway", QtGui.QMessageBox.AcceptRole)
    cancel = box.addButton(QtGui.QMessageBox.Cancel)
    box.setDefaultButton(cancel)
    box.exec_()
    return box.clickedButton() is go
