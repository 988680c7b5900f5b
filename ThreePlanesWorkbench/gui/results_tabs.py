"""The results views as document tabs, as FreeCAD's spreadsheet views: open one (or bring
it back) for a Result or a calibration not kept yet, and keep them in step with the
document.

One view per Result: showing it again brings its tab to the front, refreshed; a
Verification of the Result added (the Verify command), changed, deleted or undone
refreshes it in place, through a document observer. A view belongs to its document, as
a spreadsheet's does: closing the document (or deleting the Result) closes it. The
content is ``usecases.results_content``'s (a Result's through
``document.results_view_data``); the widget is ``gui/results_view.py``'s.
"""

import FreeCAD
import FreeCADGui
from PySide import QtCore, QtGui

from ThreePlanesWorkbench.document.kinds import kind_of
from ThreePlanesWorkbench.document.objects import VerificationProxy
from ThreePlanesWorkbench.document.results_view_data import result_content
from ThreePlanesWorkbench.gui import preferences
from ThreePlanesWorkbench.gui.icons import icon
from ThreePlanesWorkbench.gui.results_view import ResultsView


def mdi_area():
    """FreeCAD's document area (where 3D views and spreadsheets are tabs)."""
    return FreeCADGui.getMainWindow().findChild(QtGui.QMdiArea)


#: Properties of a Verification that change what its Result's view shows.
VERIFICATION_PROPERTIES = ("Result", "ErrorsJson", "Poses", "Label")


class _DocumentWatcher:
    """Closes the views of a document when it closes, and of a Result when it is deleted;
    refreshes a document's Result views when a Verification is added, changed, deleted
    or undone (FreeCAD's document observer API)."""

    def slotDeletedDocument(self, doc):  # FreeCAD API
        close_views(lambda view: view.document == doc.Name)

    def slotDeletedObject(self, obj):  # FreeCAD API
        try:
            key = (obj.Document.Name, obj.Name)
        except (AttributeError, RuntimeError):
            return
        close_views(lambda view: view.key == key)
        if kind_of(obj) == VerificationProxy.Type:
            refresh_later(key[0])

    def slotCreatedObject(self, obj):  # FreeCAD API; a redo brings a Verification back so
        if kind_of(obj) == VerificationProxy.Type:
            try:
                refresh_later(obj.Document.Name)
            except (AttributeError, RuntimeError):
                pass

    def slotChangedObject(self, obj, prop):  # FreeCAD API; called for every change: cheap
        if prop in VERIFICATION_PROPERTIES and kind_of(obj) == VerificationProxy.Type:
            try:
                refresh_later(obj.Document.Name)
            except (AttributeError, RuntimeError):
                pass


#: Documents whose Result views are to be refreshed when the event loop next runs.
_PENDING_REFRESH = set()


def refresh_later(document):
    """Refresh the Result views of ``document`` (a name) once the change in progress is
    done: a Verification's properties are set one by one, in one transaction."""
    if not _PENDING_REFRESH:
        QtCore.QTimer.singleShot(0, _refresh_pending)
    _PENDING_REFRESH.add(document)


def _refresh_pending():
    documents = set(_PENDING_REFRESH)
    _PENDING_REFRESH.clear()
    for document in documents:
        refresh_views(document)


def refresh_views(document):
    """Show again, in place, what the document keeps for each open view of its Results."""
    doc = FreeCAD.listDocuments().get(document)
    if doc is None:  # closed meanwhile: its views went with it
        return
    for view in open_views():
        result = doc.getObject(view.key[1]) if view.key and view.key[0] == document else None
        if result is not None:
            view.show_content(result_content(result, preferences.length_unit(),
                                             preferences.angle_unit_in_words()),
                              stale=getattr(result, "StaleBecause", ""))


_WATCHER = []


def _watch_documents():
    if not _WATCHER:
        _WATCHER.append(_DocumentWatcher())
        FreeCAD.addDocumentObserver(_WATCHER[0])


def open_views():
    """The results views shown, as :class:`ResultsView` widgets."""
    # A sub-window the area made at the address of a deleted widget may come back with
    # that widget's stale wrapper (see gui/forms.py), not a QMdiSubWindow: it is skipped
    # (a view in it is missed by this call) rather than raising in a document observer.
    windows = [s for s in mdi_area().subWindowList() if isinstance(s, QtGui.QMdiSubWindow)]
    return [s.widget() for s in windows if isinstance(s.widget(), ResultsView)]


def close_views(which):
    """Close the results views for which ``which(view)`` is true."""
    for view in open_views():
        if which(view):
            view.subwindow.close()


def show_results(content, key=None, stale="", document=None):
    """Open (or bring back) the results view of ``content`` (a ``ResultsContent``) as a
    sub-window of FreeCAD's document area; returns the :class:`ResultsView`.

    ``key`` identifies the Result, (document name, object name) (None: a calibration
    not kept, always a new view); ``stale`` (the Result's StaleBecause) is shown as a
    warning above the tabs; ``document`` (a name; default the key's) closes the view
    when it closes.
    """
    _watch_documents()
    if key is not None:
        close_views(lambda view: view.key == key)
    view = ResultsView(content, stale)
    view.key = key
    view.document = document or (key[0] if key else None)
    area = mdi_area()
    sub = area.addSubWindow(view)
    sub.setWindowTitle(f"Results: {content.title}")
    sub.setWindowIcon(QtGui.QIcon(icon("ThreePlanes_ShowResults")))
    sub.setAttribute(QtCore.Qt.WA_DeleteOnClose)
    view.subwindow = sub
    sub.show()
    area.setActiveSubWindow(sub)
    return view


def show_result(result):
    """Open the results view of a Result object (from what the document keeps)."""
    content = result_content(result, preferences.length_unit(),
                             preferences.angle_unit_in_words())
    return show_results(content, key=(result.Document.Name, result.Name),
                        stale=getattr(result, "StaleBecause", ""))

