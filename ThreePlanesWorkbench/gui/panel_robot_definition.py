"""Task panel "Define the robot": bind the nominal robot to the CAD model's joints and tracks.

For each of the six links the user picks in the 3D view (or the tree) the
platform joint centre, the carriage joint centre at home and the track, and
optionally two stroke limits and the link solid; a selection gate admits only
the kinds of feature the active slot takes (``document.robot_object``:
vertices, spherical faces, circular edges, datum points, coordinate systems
for points; linear edges, cylindrical faces, datum lines for tracks) and a
line above the link's slots says at once why a click was refused. Each pick
fills the active slot and moves on to the next empty one (and to the next link
when a link is done).

As you pick the panel reads the features (``robot_features.read_robot``, the
same code the Robot object recomputes with), shows the current link's values
in the platform frame {p}, and runs the engine's checks: each link's message
stands next to it in the "Links" list (red: refused, orange: a warning). A
Coin drawing over the model shows every link (``gui.robot_drawing``): joint
markers, the link, the track arrow over the stroke; the current link in
orange. "Fill from naming convention" fills all six from P1..P6, B1..B6,
T1..T6, L1..L6 / l1..l6. OK creates (or changes) the ``ThreePlanes::Robot``
in one undoable transaction; it is refused while a check fails.

The form is ``resources/ui/robot_definition.ui``; it fits FreeCAD's default
Combo View (264 px).
"""

import FreeCADGui
from PySide import QtCore, QtGui

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.document import geometry, kinds, make_robot
from ThreePlanesWorkbench.document.conversions import matrix_from_placement
from ThreePlanesWorkbench.document.robot_features import (LENGTH_SOURCES, LinkPicks,
                                                          picks_from_naming_convention, point_of,
                                                          read_robot, track_of)
from ThreePlanesWorkbench.document.robot_object import robot_picks
from ThreePlanesWorkbench.engine.robot.robot_definition import (CLOSURE_TOLERANCE_MM,
                                                                ON_TRACK_TOLERANCE_MM)
from ThreePlanesWorkbench.gui import overlays, robot_drawing
from ThreePlanesWorkbench.gui.forms import finder, load_form
from ThreePlanesWorkbench.gui.icons import icon
from ThreePlanesWorkbench.gui.picking_panel import PickingPanel
from ThreePlanesWorkbench.gui.styles import ERROR_STYLE, OK_STYLE, WARN_STYLE
from ThreePlanesWorkbench.usecases.robot_definition_summary import (definition_status,
                                                                  link_state,
                                                                  link_values_text)

#: The slots of a link, in picking order, and their names in the form.
SLOTS = ("platform", "carriage", "track", "limits", "length")
FORM_NAMES = {"platform": "Platform", "carriage": "Carriage", "track": "Track",
              "limits": "Limits", "length": "Length"}
#: Slots a pick moves on through (limits and the link solid are asked for by the user).
REQUIRED = ("platform", "carriage", "track")
#: Text colours of a link's check message.
STATE_STYLES = {"ok": OK_STYLE, "error": ERROR_STYLE, "warning": WARN_STYLE, "incomplete": ""}


def describe(pick):
    """``"Face1 of Ball3"``: a pick as a field shows it (the element first, it tells most)."""
    if not pick:
        return ""
    obj, sub = pick
    owner, element = geometry.resolve_element(obj, sub) if sub and "." in sub else (obj, sub)
    return f"{element} of {owner.Label}" if element else owner.Label


class FeatureGate:
    """``Gui.Selection.addSelectionGate`` filter: only what the panel's active slot takes."""

    def __init__(self, panel):
        self.panel = panel
        self.rejected = 0
        self.last_refusal = ""

    def allow(self, doc, obj, sub):
        try:
            if doc.Name != self.panel.doc.Name:
                return False
        except ReferenceError:  # the panel's document was closed
            return False
        reason = self.panel.refusal(obj, sub)
        if reason is None:
            return True
        self.rejected += 1
        self.last_refusal = reason
        self.panel.show_refusal(reason)
        return False


class DefineRobotPanel(PickingPanel):
    """The panel; ``form`` is its widget, ``picks`` the six links' :class:`LinkPicks`.

    With ``robot`` (a ThreePlanes::Robot) the panel starts from its features and OK
    changes that object instead of creating a new one.
    """

    def __init__(self, doc, robot=None):
        self.doc = doc
        self.robot = robot
        self.created = None
        self.reading = None
        self.picks = robot_picks(robot) if robot is not None else [LinkPicks()
                                                                    for _ in range(LINKS)]
        self.link = 1          # the link being edited, 1..6
        self.active = "platform"
        self.gate = FeatureGate(self)
        self.form = load_form("robot_definition")
        self.form.setWindowIcon(QtGui.QIcon(icon("ThreePlanes_DefineRobot")))
        self._find_widgets()
        self._connect()
        self._fill_planes()
        gui_doc = FreeCADGui.getDocument(doc.Name)
        view = gui_doc.activeView() if gui_doc is not None else None
        self.overlay = overlays.ViewOverlay(view) if view is not None and hasattr(
            view, "getSceneGraph") else None
        self.drawing = robot_drawing.RobotDrawing()
        if self.overlay is not None:
            self.overlay.add(self.drawing)
        self.start_picking(self.gate)
        first_open = next((i for i in range(1, LINKS + 1) if self._next_slot(i)), 1)
        self.set_link(first_open)

    # -- widgets ---------------------------------------------------------------
    def _find_widgets(self):
        find = finder(self.form)
        self.planes_box = find(QtGui.QComboBox, "planesBox")
        self.fill_button = find(QtGui.QPushButton, "fillButton")
        self.link_radios = [find(QtGui.QRadioButton, f"linkRadio{i}") for i in range(1, 7)]
        self.link_checks = [find(QtGui.QLabel, f"linkCheck{i}") for i in range(1, 7)]
        self.edit_box = find(QtGui.QGroupBox, "editBox")
        self.slot_radios = {s: find(QtGui.QRadioButton, f"slot{FORM_NAMES[s]}") for s in SLOTS}
        self.fields = {s: find(QtGui.QLineEdit, f"field{FORM_NAMES[s]}") for s in SLOTS}
        self.clear_buttons = {s: find(QtGui.QToolButton, f"clear{FORM_NAMES[s]}")
                              for s in SLOTS}
        self.reversed_check = find(QtGui.QCheckBox, "reversedCheck")
        self.length_from = find(QtGui.QComboBox, "lengthFrom")
        self.length_value = find(QtGui.QDoubleSpinBox, "lengthValue")
        self.values_label = find(QtGui.QLabel, "values")
        self.link_problems = find(QtGui.QLabel, "linkProblems")
        self.status_label = find(QtGui.QLabel, "status")
        self.refusal_label = find(QtGui.QLabel, "refusal")
        self.refusal_label.setStyleSheet(WARN_STYLE)
        self.refusal_label.hide()
        mono = QtGui.QFont("Monospace")
        mono.setStyleHint(QtGui.QFont.TypeWriter)
        self.values_label.setFont(mono)
        self.values_label.setTextInteractionFlags(QtCore.Qt.TextSelectableByMouse)
        # Room kept for the values and messages: the task box does not grow once shown.
        lines = self.form.fontMetrics().lineSpacing()
        self.values_label.setMinimumHeight(8 * QtGui.QFontMetrics(mono).lineSpacing())
        self.status_label.setMinimumHeight(3 * lines)
        link_group = QtGui.QButtonGroup(self.form)
        for radio in self.link_radios:
            link_group.addButton(radio)
        slot_group = QtGui.QButtonGroup(self.form)
        for radio in self.slot_radios.values():
            slot_group.addButton(radio)
        self.placeholders = {"platform": "click a joint centre", "carriage": "click a joint "
                             "centre", "track": "click a rail or line", "limits": "track's ends",
                             "length": "click the link's solid"}
        for slot, field in self.fields.items():
            field.setPlaceholderText(self.placeholders[slot])

    def _connect(self):
        for i, radio in enumerate(self.link_radios, start=1):
            radio.toggled.connect(lambda on, n=i: on and self.set_link(n))
        for slot, radio in self.slot_radios.items():
            radio.toggled.connect(lambda on, s=slot: on and self._set_active(s))
            self.clear_buttons[slot].clicked.connect(lambda checked=False, s=slot:
                                                     self.clear_slot(s))
        self.reversed_check.toggled.connect(self._reversed_changed)
        self.length_from.currentIndexChanged.connect(self._length_from_changed)
        self.length_value.valueChanged.connect(self._length_value_changed)
        self.fill_button.clicked.connect(self.fill_from_naming_convention)
        self.planes_box.currentIndexChanged.connect(lambda index: self.refresh())

    def _fill_planes(self):
        planes = kinds.find(self.doc, "ThreePlanes::Planes")
        self.planes_box.blockSignals(True)
        for obj in planes:
            self.planes_box.addItem(obj.Label, obj.Name)
        if self.robot is not None and self.robot.Planes is not None:
            self.planes_box.setCurrentIndex(max(self.planes_box.findData(self.robot.Planes.Name),
                                                0))
        self.planes_box.blockSignals(False)

    def planes(self):
        name = self.planes_box.currentData()
        return self.doc.getObject(name) if name else None

    # -- the link and slot being edited --------------------------------------------
    def set_link(self, number):
        """Edit link ``number`` (1..6): its fields, values and checks; the first empty slot."""
        self.link = number
        radio = self.link_radios[number - 1]
        if not radio.isChecked():
            radio.setChecked(True)
        self.edit_box.setTitle(f"Link {number}")
        self._show_link()
        self._set_active(self._next_slot(number) or "platform")
        self.refresh()

    def _next_slot(self, number):
        pick = self.picks[number - 1]
        return next((s for s in REQUIRED if not getattr(pick, s)), None)

    def _set_active(self, slot):
        self.active = slot
        radio = self.slot_radios[slot]
        if not radio.isChecked():
            radio.setChecked(True)

    def _show_link(self):
        pick = self.picks[self.link - 1]
        for slot in ("platform", "carriage", "track"):
            self._show_field(slot, describe(getattr(pick, slot)))
        self._show_field("limits", ", ".join(describe(p) for p in pick.limits))
        self._show_field("length", pick.length_object.Label if pick.length_object else "")
        for widget in (self.reversed_check, self.length_from, self.length_value):
            widget.blockSignals(True)
        self.reversed_check.setChecked(bool(pick.reversed))
        self.length_from.setCurrentIndex(LENGTH_SOURCES.index(pick.length_from))
        self.length_value.setValue(float(pick.length))
        self.length_value.setToolTip(f"bound to {pick.length_expression}"
                                     if pick.length_expression else "The link length (mm)")
        for widget in (self.reversed_check, self.length_from, self.length_value):
            widget.blockSignals(False)
        self._enable_length()

    def _show_field(self, slot, text):
        field = self.fields[slot]
        field.setText(text)
        field.setCursorPosition(0)
        field.setToolTip(text or self.slot_radios[slot].toolTip())

    def _enable_length(self):
        source = self.picks[self.link - 1].length_from
        self.length_value.setEnabled(source == "Value")
        for widget in (self.slot_radios["length"], self.fields["length"],
                       self.clear_buttons["length"]):
            widget.setEnabled(source == "Link solid or line")

    def clear_slot(self, slot):
        self._clear_refusal()
        pick = self.picks[self.link - 1]
        if slot == "limits":
            pick.limits = []
        elif slot == "length":
            pick.length_object = None
        else:
            setattr(pick, slot, None)
        self._show_link()
        self._set_active(slot)
        self.refresh()

    def _reversed_changed(self, on):
        self.picks[self.link - 1].reversed = bool(on)
        self.refresh()

    def _length_from_changed(self, index):
        pick = self.picks[self.link - 1]
        pick.length_from = LENGTH_SOURCES[index]
        self._enable_length()
        if pick.length_from == "Link solid or line":
            self._set_active("length")
        self.refresh()

    def _length_value_changed(self, value):
        pick = self.picks[self.link - 1]
        pick.length = float(value)
        pick.length_expression = ""  # a value typed in replaces a binding
        self.length_value.setToolTip("The link length (mm)")
        self.refresh()

    # -- selection ---------------------------------------------------------------------
    def refusal(self, obj, sub):
        """Why the active slot does not take ``obj``'s ``sub``, or None when it does."""
        try:
            if self.active == "track":
                track_of(obj, sub)
            elif self.active == "length":
                owner = geometry.resolve_element(obj, sub)[0] if sub and "." in sub else obj
                shape = getattr(owner, "Shape", None)
                if shape is None or shape.isNull() or not (shape.Faces or shape.Edges):
                    return f"{owner.Label} is not a solid or a line"
            else:
                point_of(obj, sub)
        except InputError as error:
            return error.message
        return None

    def addSelection(self, doc_name, obj_name, sub, pnt=None):  # FreeCAD API
        try:
            mine = doc_name == self.doc.Name
        except ReferenceError:  # the document was closed under the panel: stop listening
            FreeCADGui.Selection.removeObserver(self)
            return
        if not mine:
            return
        obj = self.doc.getObject(obj_name)
        if obj is None or self.refusal(obj, sub or "") is not None:
            return
        self.take(obj, sub or "")
        # The same feature may be wanted again (another link's slot): let a click re-select it.
        QtCore.QTimer.singleShot(0, FreeCADGui.Selection.clearSelection)

    def show_refusal(self, reason):
        """The gate refused a feature: say why at once (FreeCAD asks the gate when the
        pointer moves onto a feature too), above the link's slots, until a feature is
        taken or a slot cleared."""
        self.refusal_label.setText(f"Refused: {reason}.")
        self.refusal_label.show()

    def _clear_refusal(self):
        self.gate.last_refusal = ""
        self.refusal_label.clear()
        self.refusal_label.hide()

    def take(self, obj, sub):
        """Fill the active slot with ``(obj, sub)`` and move on to the next empty one."""
        pick = self.picks[self.link - 1]
        self._clear_refusal()
        if self.active == "limits":
            # A third limit starts the pair again: the last two clicks are the limits.
            pick.limits = (pick.limits if len(pick.limits) < 2 else []) + [(obj, sub)]
        elif self.active == "length":
            owner = geometry.resolve_element(obj, sub)[0] if sub and "." in sub else obj
            pick.length_object = owner
        else:
            setattr(pick, self.active, (obj, sub))
        self._show_link()
        if self.active in REQUIRED:
            following = self._next_slot(self.link)
            if following:
                self._set_active(following)
            else:
                nxt = next((i for i in range(self.link + 1, LINKS + 1) if self._next_slot(i)),
                           None)
                if nxt is not None:
                    self.set_link(nxt)
                    return
        self.refresh()

    def fill_from_naming_convention(self):
        try:
            self.picks = picks_from_naming_convention(self.doc)
        except InputError as error:
            self._status(f"Not filled: {error.message}", ERROR_STYLE)
            return
        self.set_link(1)

    # -- reading, checks and the drawing -----------------------------------------------
    def _tolerances(self):
        if self.robot is not None:
            return (float(self.robot.OnTrackTolerance.Value),
                    float(self.robot.ClosureTolerance.Value))
        return ON_TRACK_TOLERANCE_MM, CLOSURE_TOLERANCE_MM

    def refresh(self):
        """Read the picks, show the checks next to each link, the values, the drawing."""
        planes = self.planes()
        self.reading = read_robot(planes, self.picks, *self._tolerances())
        definition = self.reading.definition
        states = []
        for i in range(1, LINKS + 1):
            state, text = self._link_state(i)
            states.append(state)
            label = self.link_checks[i - 1]
            label.setText(text)
            label.setStyleSheet(STATE_STYLES[state])
            label.setToolTip(text)
        self._show_values()
        state, text = definition_status(definition, self.reading.geometry)
        self._status(text, STATE_STYLES[state])
        self._draw(states)

    def _link_state(self, i):
        """``(state, text)`` of link ``i`` for its line in the Links list."""
        picked = any(getattr(self.picks[i - 1], s) for s in REQUIRED)
        return link_state(self.reading.definition, i, picked)

    def _show_values(self):
        """The current link's values in {p}: joints, track direction, stroke, length."""
        geometry_d = self.reading.geometry[self.link - 1]
        planes = self.planes()
        problems = self.reading.definition.problems_of(self.link)
        self.link_problems.setText("\n".join(p.message for p in problems
                                             if not p.message.startswith("no ")))
        self.link_problems.setStyleSheet(ERROR_STYLE if any(p.severity == "error"
                                                            for p in problems) else WARN_STYLE)
        if geometry_d is None or planes is None or "Invalid" in planes.State:
            self.values_label.setText("")
            return
        self.values_label.setText(link_values_text(matrix_from_placement(planes.NominalFrame),
                                                   geometry_d))

    def _draw(self, states):
        sketches = [robot_drawing.sketch_of(i, g, "error" if s == "error" else
                                            ("incomplete" if g is None else "ok"))
                    for i, (g, s) in enumerate(zip(self.reading.geometry, states), start=1)]
        self.drawing.set_links(sketches, current=self.link)

    def _status(self, text, style):
        self.status_label.setText(text)
        self.status_label.setStyleSheet(style)

    # -- task dialog API -----------------------------------------------------------------
    def accept(self):
        self.refresh()
        planes = self.planes()
        if self.reading.definition.params is None or planes is None:
            QtGui.QApplication.beep()
            return False
        try:
            if self.robot is not None:
                self.created = make_robot.set_robot(self.robot, self.picks, planes=planes)
            else:
                self.created = make_robot.make_robot(self.doc, planes, self.picks)
        except InputError as error:
            self._status(f"Not kept: {error}", ERROR_STYLE)
            return False
        self._close()
        return True


