"""How every make-function changes a document: in ONE transaction, objects made with their
view providers, and a recompute that names the object it failed on.

On any error the transaction is aborted and the document is as it was (no object
half-made, no property half-set), and the error propagates (bad input is an
:class:`~ThreePlanesWorkbench.core.errors.InputError`). When the caller already
has a transaction open (a GUI command, a script grouping several steps), the
make-functions join it and the caller decides.
"""

import contextlib

import FreeCAD
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.document import view_hook


@contextlib.contextmanager
def transaction(doc, name):
    """One undoable step named ``name``: committed on success, aborted on any exception.

    Joins a transaction the caller already opened. Documents opened by a
    plain script have undo switched off (``UndoMode`` 0), which would make
    abort a no-op; it is switched on here.
    """
    if doc.HasPendingTransaction or FreeCAD.getActiveTransaction() is not None:
        yield
        return
    if not doc.UndoMode:
        doc.UndoMode = 1
    doc.openTransaction(name)
    try:
        yield
    except BaseException:
        abort_transaction(doc)
        raise
    doc.commitTransaction()


def abort_transaction(doc):
    """Abort ``doc``'s transaction, and the application's one with it.

    A transaction in which nothing changed (a step refused before its first
    change) is only the application's *active* transaction: ``abortTransaction``
    leaves it open, and the next change of any document (a calibration) would
    join it under its name. It is closed here.
    """
    doc.abortTransaction()
    if FreeCAD.getActiveTransaction() is not None:
        FreeCAD.closeActiveTransaction(True)


def recompute_checked(doc, objects):
    """Recompute and raise an InputError naming the first object that failed."""
    doc.recompute()
    for obj in objects:
        if "Invalid" in obj.State or "Error" in obj.State:
            message = obj.getStatusString() if hasattr(obj, "getStatusString") else "invalid"
            raise InputError(f"{obj.Label}: {message}", element=obj.Label)


def new_object(doc, type_name, proxy_class, name, label=None):
    """A ``type_name`` object ``name`` (``label``) with ``proxy_class``'s properties and
    the GUI's view provider (:mod:`.view_hook`), in ``doc``'s open transaction."""
    obj = doc.addObject(type_name, name)
    proxy_class(obj)
    if label:
        obj.Label = label
    view_hook.attach(obj)
    return obj
