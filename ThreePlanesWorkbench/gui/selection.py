"""Selection helpers: a gate that admits planar faces only, face look-up, and the
closing of a task panel that picks in the 3D view."""

import FreeCADGui
import Part
from PySide import QtGui

from ThreePlanesWorkbench.gui.form_lifetime import when_deleted


def planar_face(obj, sub):
    """The face ``sub`` (e.g. ``"Face3"``) of ``obj`` when it is planar, else None.

    ``sub`` may be a sub-object path (``"Body.Pad.Face3"``) as 0.20 passes them;
    the face comes back placed in the document's global frame.
    """
    if not sub or not sub.split(".")[-1].startswith("Face"):
        return None
    try:
        face = obj.getSubObject(sub)
    except Exception:  # FreeCAD raises assorted errors for bad paths
        return None
    if not isinstance(face, Part.Face):
        return None
    return face if isinstance(face.Surface, Part.Plane) else None


class PlanarFaceGate:
    """``Gui.Selection.addSelectionGate`` filter: planar faces only.

    ``rejected`` counts refusals and ``last_refusal`` says why; ``on_refusal(reason)``,
    when given, is called at each refusal, so that the panel says why at once. FreeCAD
    asks the gate when the pointer moves onto an element too (pre-selection, with the
    forbidden cursor) and again at the click: either way the element cannot be picked.
    """

    def __init__(self, on_refusal=None):
        self.rejected = 0
        self.last_refusal = ""
        self.on_refusal = on_refusal

    def allow(self, doc, obj, sub):
        if not sub:
            # Whole objects may be pre-selected by hovering the tree; they never fill a slot.
            return False
        if planar_face(obj, sub) is not None:
            return True
        self.rejected += 1
        self.last_refusal = f"{obj.Label}.{sub} is not a planar face"
        if self.on_refusal is not None:
            self.on_refusal(self.last_refusal)
        return False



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
