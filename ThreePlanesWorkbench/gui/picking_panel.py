"""The base class of a task panel that picks in the 3D view (:class:`PickingPanel`).

It installs the panel's selection gate and observer and releases them, with the
panel's overlay, once, however the dialog closes.
"""

import FreeCADGui
from PySide import QtGui

from ThreePlanesWorkbench.gui.form_lifetime import when_deleted

#: The gate a picking panel installed last and has not removed (FreeCAD holds one gate
#: at a time and cannot say whose it is): a panel removes the gate only while it is its own.
_installed_gate = None


class PickingPanel:
    """Closing of a task panel that picks in the 3D view: it observes the selection
    through a gate and draws an ``overlay`` (an object with ``remove()``, or None).
    Cancel leaves the document as it was.

    FreeCAD calls neither ``accept`` nor ``reject`` when the dialog is closed another
    way (``FreeCADGui.Control.closeDialog()``, a command of another workbench closing
    it for its own): it deletes the ``form`` (at once, in 0.20's closeDialog). So the
    observer, the gate and the overlay are released when the form is deleted
    (:meth:`start_picking`, through ``form_lifetime.when_deleted``), whoever closed it, once; the
    release touches no widget (they are being deleted).
    """

    def start_picking(self, gate):
        """Install ``gate`` and this panel as selection observer, released with the form."""
        global _installed_gate
        self.gate = gate
        self._released = False
        FreeCADGui.Selection.clearSelection()
        FreeCADGui.Selection.addSelectionGate(gate)
        _installed_gate = gate
        FreeCADGui.Selection.addObserver(self)
        self._form_watch = when_deleted(self.form, self.release)

    def getStandardButtons(self):  # FreeCAD API
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

    def reject(self):
        self._close()
        return True

    def release(self):
        """Stop observing the selection, remove the gate (if still this panel's) and the
        overlay; called by OK, Cancel and the form's deletion, acts once."""
        global _installed_gate
        if getattr(self, "_released", True):
            return
        self._released = True
        FreeCADGui.Selection.removeObserver(self)
        if _installed_gate is self.gate:
            FreeCADGui.Selection.removeSelectionGate()
            _installed_gate = None
        overlay, self.overlay = self.overlay, None
        if overlay is not None:
            try:
                overlay.remove()
            except (RuntimeError, ReferenceError):
                pass  # the view went first (its document closed): nothing is left to remove

    def _close(self):
        self.release()
        FreeCADGui.Control.closeDialog()
