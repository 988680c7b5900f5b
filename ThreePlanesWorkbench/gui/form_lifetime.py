"""A task panel told when its form is deleted, however its dialog closed.

FreeCAD calls neither ``accept`` nor ``reject`` when a task dialog is closed another
way (``FreeCADGui.Control.closeDialog()``, a command of another workbench closing it
for its own): it deletes the panel's ``form`` (at once, in 0.20's closeDialog). A
panel that holds something beyond its widgets (a selection observer, a gate, a
drawing in the 3D view, a job on its worker) lets it go in :func:`when_deleted`'s
callback, which must touch no widget: they are being deleted.
"""

from PySide import QtCore


class _DeletionWatch(QtCore.QObject):
    """Calls ``on_deleted()`` from a slot without arguments, connected to the
    ``destroyed`` signal of a QObject that :func:`when_deleted` makes in Python as a
    child of the form (Qt deletes it with the form).

    Not the form's own ``destroyed``: connected to it (a lambda or this slot alike),
    later forms came back from the loader as dead wrappers ("Internal C++ object
    already deleted" in ``load_form``, tp_gui_panel_close), as if the binding kept
    the wrapper of the form (which the loader, not Python, made) and handed it to a
    new form at the same address. A QObject made in Python is one whose deletion the
    binding sees; with it the test's 8 closings in turn pass.
    """

    def __init__(self, on_deleted):
        super().__init__()
        self.on_deleted = on_deleted

    @QtCore.Slot()
    def form_deleted(self):
        self.on_deleted()


def when_deleted(form, callback):
    """Call ``callback()`` when ``form`` is deleted; returns the watch, which the panel
    keeps (it must outlive the form)."""
    watch = _DeletionWatch(callback)
    QtCore.QObject(form).destroyed.connect(watch.form_deleted)
    return watch
