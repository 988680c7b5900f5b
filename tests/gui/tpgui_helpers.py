"""Shared helpers of the GUI tests (not a test module: its name does not match tp_gui_*)."""
import json
import os
import shutil
import tempfile
import time

import FreeCAD
import FreeCADGui as Gui
import numpy as np
from PySide import QtCore, QtGui

SHOTS = os.environ.get("TP_SCREENSHOTS", os.path.abspath("build/screenshots"))


def events(rounds=3):
    for _ in range(rounds):
        QtGui.QApplication.processEvents()


def answer(button_text, tries=250):
    """Click ``button_text`` in the next modal question box (within ``tries`` * 20 ms).

    Returns a list that receives the question's text (empty: no question was asked)."""
    asked = []

    def click(left=tries):
        box = QtGui.QApplication.activeModalWidget()
        if not isinstance(box, QtGui.QMessageBox):
            if left > 0:
                QtCore.QTimer.singleShot(20, lambda: click(left - 1))
            return
        asked.append(box.text())
        for button in box.buttons():
            if button.text().replace("&", "") == button_text:
                button.click()
                return
        asked.append(f"no button {button_text!r} in "
                     f"{[b.text() for b in box.buttons()]}")
        box.reject()
    QtCore.QTimer.singleShot(0, click)
    return asked


def wait_until(predicate, timeout=30.0, step=0.02):
    """Process events until ``predicate()`` is true; False after ``timeout`` seconds."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        QtGui.QApplication.processEvents(QtCore.QEventLoop.AllEvents, 50)
        if predicate():
            return True
        time.sleep(step)
    return predicate()


#: Width (px) of the dock holding the task panels on a fresh FreeCAD profile under Xvfb
#: (1280x1024), by FreeCAD version: the panels must fit it, as users first see them.
#: 0.20 shows one "Combo View" dock (model tree and tasks on two tabs inside it); 1.0
#: has a "Model" and a "Tasks" dock, tabbed together (Tasks' own size hint is 216 px,
#: Model's 260: the tabs get the larger). Measured by starting FreeCAD with an empty
#: HOME and reading the dock's width; it is the largest size hint of the dock and the
#: docks tabbed with it, which tp_gui_workbench checks against this table.
DEFAULT_TASK_WIDTHS = {(0, 20): 264, (1, 0): 260}


def freecad_version():
    """FreeCAD's (major, minor) version as integers, e.g. (0, 20) or (1, 0)."""
    major, minor = FreeCAD.Version()[:2]
    return int(major), int(minor)


def default_task_width():
    """The task dock's width on a fresh profile of the running FreeCAD (px): the entry
    of :data:`DEFAULT_TASK_WIDTHS` for the newest version not after the running one."""
    version = freecad_version()
    known = [v for v in DEFAULT_TASK_WIDTHS if v <= version] or [min(DEFAULT_TASK_WIDTHS)]
    return DEFAULT_TASK_WIDTHS[max(known)]


def task_dock():
    """The dock widget that shows the task panels, as the running FreeCAD lays it out
    (0.20's Combo View, 1.0's Tasks): the dock holding FreeCAD's task view widget."""
    window = Gui.getMainWindow()
    for dock in window.findChildren(QtGui.QDockWidget):
        if any(child.metaObject().className() == "Gui::TaskView::TaskView"
               for child in dock.findChildren(QtGui.QWidget)):
            return dock
    raise LookupError("no dock of FreeCAD's main window holds the task view")


def set_task_dock_width(width=None):
    """Set the task dock's width under Xvfb, by default to the width it has on a fresh
    profile of this FreeCAD version (earlier tests may have widened it), and show it
    (on 1.0 it shares a tab with the model tree); returns the width it got (px)."""
    window = Gui.getMainWindow()
    dock = task_dock()
    dock.show()
    dock.raise_()
    window.resizeDocks([dock], [width or default_task_width()], QtCore.Qt.Horizontal)
    events()
    return dock.width()


def task_view(form):
    """The scroll area of the task view that shows ``form`` (its first QScrollArea ancestor)."""
    widget = form.parentWidget()
    while widget is not None and not isinstance(widget, QtGui.QScrollArea):
        widget = widget.parentWidget()
    return widget


def _inside_item_view(widget, form):
    parent = widget.parentWidget()
    while parent is not None and parent is not form:
        if isinstance(parent, QtGui.QAbstractItemView):
            return True
        parent = parent.parentWidget()
    return False


#: room a line edit needs besides its text (frame and text margins), px
EDIT_CHROME = 8


def cut_widgets(form):
    """What of ``form`` a user cannot see in its task view, as readable strings (empty: fits).

    Every shown control must lie within the task view's visible width (no horizontal
    scrolling of the panel), and its text must not be cut: buttons, check boxes and
    radio buttons get their size hint's width, labels without word wrap too, word-wrapped
    labels their longest word and the height their text needs, combo boxes their current
    text, read-only line edits their whole text (fields the user types in, line edits and
    editable combo boxes, scroll their text and are only checked for their place). Widgets inside tables and lists (their cells and headers) are left out:
    the table widget itself is checked.
    """
    events()
    area = task_view(form)
    viewport = area.viewport() if area is not None else form
    visible = viewport.width()
    found = []
    if area is not None and area.horizontalScrollBar().maximum() > 0:
        found.append(f"the task view scrolls sideways by {area.horizontalScrollBar().maximum()} px")
    kinds = (QtGui.QAbstractButton, QtGui.QLineEdit, QtGui.QComboBox, QtGui.QLabel,
             QtGui.QProgressBar, QtGui.QAbstractSpinBox, QtGui.QAbstractItemView,
             QtGui.QTabBar, QtGui.QGroupBox)
    for widget in form.findChildren(QtGui.QWidget):
        if not isinstance(widget, kinds) or not widget.isVisibleTo(form):
            continue
        if _inside_item_view(widget, form):
            continue
        name = (f"{type(widget).__name__} {widget.objectName() or ''} "
                f"{getattr(widget, 'text', lambda: '')()!r}"[:90])
        left = widget.mapTo(viewport, QtCore.QPoint(0, 0)).x() if area else widget.x()
        if left < 0 or left + widget.width() > visible:
            found.append(f"{name}: x {left}..{left + widget.width()} outside 0..{visible}")
            continue
        fm = widget.fontMetrics()
        if isinstance(widget, QtGui.QAbstractButton):
            if widget.sizeHint().width() > widget.width():
                found.append(f"{name}: text cut ({widget.width()} of {widget.sizeHint().width()} px)")
        elif isinstance(widget, QtGui.QLabel) and widget.text() and widget.pixmap() is None:
            if widget.wordWrap():
                words = widget.text().replace("\u200b", " ").split()
                longest = max((fm.horizontalAdvance(w) for w in words), default=0)
                if longest > widget.contentsRect().width():
                    found.append(f"{name}: a word of {longest} px in {widget.contentsRect().width()}")
                # a task box does not grow once shown: a wrapped text may be clipped below
                needed = widget.heightForWidth(widget.width())
                if needed > widget.height():
                    found.append(f"{name}: text cut below ({widget.height()} of {needed} px)")
            elif widget.sizeHint().width() > widget.width():
                found.append(f"{name}: text cut ({widget.width()} of {widget.sizeHint().width()} px)")
        elif (isinstance(widget, QtGui.QComboBox) and widget.currentText()
              and not widget.isEditable()):  # an editable one scrolls like a line edit
            # the style's own text field of the combo (frame, arrow and margins excluded)
            option = QtGui.QStyleOptionComboBox()
            option.initFrom(widget)
            option.rect = widget.rect()
            field = widget.style().subControlRect(QtGui.QStyle.CC_ComboBox, option,
                                                  QtGui.QStyle.SC_ComboBoxEditField, widget)
            need = fm.horizontalAdvance(widget.currentText())
            if need > field.width():
                found.append(f"{name} {widget.currentText()!r}: text cut "
                             f"({field.width()} of {need} px)")
        elif isinstance(widget, QtGui.QLineEdit) and widget.isReadOnly() and widget.text():
            need = fm.horizontalAdvance(widget.text()) + EDIT_CHROME
            if need > widget.width():
                found.append(f"{name}: text cut ({widget.width()} of {need} px)")
    return found


def fits_columns(table):
    """True when all the columns of ``table`` show without scrolling it sideways."""
    events()
    return table.horizontalScrollBar().maximum() == 0


def save_panel(form, name):
    """Screenshot of the task panel holding ``form`` (the whole task view, as a user sees it)."""
    events()  # pending layout first: a grab right after a change shows the old geometry
    os.makedirs(SHOTS, exist_ok=True)
    docks = [d for d in Gui.getMainWindow().findChildren(QtGui.QDockWidget)
             if d.isVisible() and d.isAncestorOf(form)]
    target = docks[0] if docks else form
    path = os.path.join(SHOTS, name)
    target.grab().save(path)
    return path


def save_view(name, width=900, height=700):
    os.makedirs(SHOTS, exist_ok=True)
    view = Gui.activeDocument().activeView()
    Gui.updateGui()
    path = os.path.join(SHOTS, name)
    view.saveImage(path, width, height, "White")
    return path


def save_task_dock(name):
    """Screenshot of the task dock (the task panel shown, whoever opened it)."""
    events()
    os.makedirs(SHOTS, exist_ok=True)
    dock = task_dock()
    dock.raise_()
    events()
    path = os.path.join(SHOTS, name)
    dock.grab().save(path)
    return path


class NarrowPanelCase:
    """Mixin of ``unittest.TestCase`` for tests of task panels at the task dock's default
    width (this FreeCAD version's own) on the digital twin's campaigns (``class T(NarrowPanelCase, unittest.TestCase)``).

    The class gets a temporary ``folder`` (removed after its tests) and ``twin``
    (``make_twin(seed=3)``); :meth:`write_campaign` writes a campaign into a folder.
    Each test gets the workbench active, the task dock at :func:`default_task_width`
    and a new document ``self.doc`` (named :attr:`document_name`), closed after the
    test with any task dialog still open.
    """

    folder_prefix = "tp-gui-"
    document_name = "TpNarrowPanel"

    @classmethod
    def setUpClass(cls):
        from ThreePlanesWorkbench.engine.simulate.twin import make_twin
        super().setUpClass()
        cls.folder = tempfile.mkdtemp(prefix=cls.folder_prefix)
        cls.twin = make_twin(seed=3)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.folder, ignore_errors=True)
        super().tearDownClass()

    @classmethod
    def write_campaign(cls, folder, poses):
        """The twin's campaign of ``poses`` poses besides home (points.csv, motors.csv...)
        written into ``folder``; returns ``folder``."""
        from ThreePlanesWorkbench.usecases.simulated_campaign import write_simulated_campaign
        write_simulated_campaign(cls.twin, folder,
                                 cls.twin.calibration_motors(poses, rng=np.random.default_rng(5)))
        return folder

    def verification_runs(self, result, poses=8):
        """(desired poses CSV, [points before], [points after]): the twin driven to
        ``poses`` random desired poses with the nominal and with ``result``'s parameters,
        each run measured as a campaign of its own in this class's folder."""
        from ThreePlanesWorkbench.engine.robot.params import RobotParameters
        from ThreePlanesWorkbench.formats.tables import write_poses
        from ThreePlanesWorkbench.usecases.simulated_campaign import write_simulated_campaign
        identified = RobotParameters.from_dict(json.loads(result.ParametersJson))
        desired = self.twin.random_poses(poses, rng=np.random.default_rng(11))
        desired_path = os.path.join(self.folder, "desired.csv")
        write_poses(desired_path, range(1, poses + 1), desired)
        runs = {}
        for run, params in (("nominal", None), ("result", identified)):
            folder = os.path.join(self.folder, f"run-{run}")
            write_simulated_campaign(self.twin, folder,
                                     np.vstack([np.zeros((1, 6)),
                                                self.twin.motors_for(desired, params)]))
            runs[run] = [os.path.join(folder, "points.csv")]
        return desired_path, runs["nominal"], runs["result"]

    def setUp(self):
        super().setUp()
        Gui.activateWorkbench("ThreePlanesWorkbench")
        self.assertLessEqual(set_task_dock_width(), default_task_width() + 2)
        self.doc = FreeCAD.newDocument(self.document_name)

    def tearDown(self):
        if Gui.Control.activeDialog():
            Gui.Control.closeDialog()
        events()
        FreeCAD.closeDocument(self.doc.Name)
        super().tearDown()


class DriveRobotPanelCase:
    """Mixin of ``unittest.TestCase`` for the Drive the robot panel's tests
    (``class T(DriveRobotPanelCase, unittest.TestCase)``).

    Each test gets the workbench active, the task dock at :func:`default_task_width`, a
    temporary ``self.folder`` (prefix :attr:`folder_prefix`) and a new document
    ``self.doc`` (:attr:`document_name`); the panel ``self.panel`` is shown at setUp
    when :attr:`open_at_setup`, else by the test (:meth:`open_panel`). After the test
    the panel is rejected, the document closed, the folder removed and the controller
    simulators named in :attr:`simulators` or added to ``self.sims`` forgotten (the
    next test's URL makes a fresh one).
    """

    folder_prefix = "tp-gui-robot-"
    document_name = "TpRobot"
    open_at_setup = False
    simulators = ()
    settle_seconds = 60

    def setUp(self):
        super().setUp()
        Gui.activateWorkbench("ThreePlanesWorkbench")
        self.assertEqual(set_task_dock_width(), default_task_width())
        self.folder = tempfile.mkdtemp(prefix=self.folder_prefix)
        self.doc = FreeCAD.newDocument(self.document_name)
        self.panel = None
        self.sims = set(self.simulators)
        if self.open_at_setup:
            self.open_panel()

    def tearDown(self):
        from ThreePlanesWorkbench.motion import simulator
        if Gui.Control.activeDialog() and self.panel is not None:
            self.panel.reject()
        events()
        FreeCAD.closeDocument(self.doc.Name)
        shutil.rmtree(self.folder, ignore_errors=True)
        for name in self.sims:
            simulator.forget(name)
        super().tearDown()

    def open_panel(self, doc=None):
        """A new Drive the robot panel on ``doc`` (this test's document) shown in the task
        dock, the one shown before rejected."""
        from ThreePlanesWorkbench.gui.panel_robot import DriveRobotPanel
        if self.panel is not None and not self.panel.closed:
            self.panel.reject()
            events()
        self.panel = DriveRobotPanel(doc or self.doc)
        Gui.Control.showDialog(self.panel)
        events()
        return self.panel

    def settle(self, timeout=None):
        """Wait until the panel's background task is done (at most ``timeout`` seconds,
        :attr:`settle_seconds` by default)."""
        self.assertTrue(wait_until(lambda: not self.panel.is_busy(),
                                   timeout=timeout or self.settle_seconds))
        events()


def shown_form(name="RobotDefinition"):
    """The form named ``name`` in the task dock (a panel a command or a double-click opened)."""
    form = task_dock().findChild(QtGui.QWidget, name)
    assert form is not None, f"no {name} panel is shown"
    return form


def task_button(text):
    """The task dialog's standard button ``text`` ("OK", "Cancel"), as a user clicks it."""
    for box in task_dock().findChildren(QtGui.QDialogButtonBox):
        for button in box.buttons():
            if button.text().replace("&", "") == text and button.isVisible():
                return button
    raise LookupError(f"no {text} button in the task dock")


class SavedFixtureCase:
    """Mixin of ``unittest.TestCase`` for the GUI's tests of a saved document fixture
    (``class T(SavedFixtureCase, unittest.TestCase)``, :attr:`fixture` naming it).

    The class gets the workbench active, ``saved`` (``tests/document/data/<fixture>.json``)
    and ``doc``, opened from a copy of ``<fixture>.FCStd`` (the checked-in file is never
    written) and closed with the copy's folder after its tests.
    """

    fixture = None

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        Gui.activateWorkbench("ThreePlanesWorkbench")
        data = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                            "document", "data")
        with open(os.path.join(data, f"{cls.fixture}.json")) as f:
            cls.saved = json.load(f)
        cls.folder = tempfile.mkdtemp(prefix=f"tp-{cls.fixture}-gui-")
        path = os.path.join(cls.folder, "fixture.FCStd")
        shutil.copy(os.path.join(data, f"{cls.fixture}.FCStd"), path)
        cls.doc = FreeCAD.openDocument(path)
        events()

    @classmethod
    def tearDownClass(cls):
        FreeCAD.closeDocument(cls.doc.Name)
        shutil.rmtree(cls.folder)
        super().tearDownClass()
