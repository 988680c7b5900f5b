"""Task panel: pick the alpha, beta and gamma faces on the model.

A selection gate admits planar faces only, and the panel says at once why it
refused an element; each click fills the active slot and moves on to the next
empty one. As soon as the three are known the panel
shows the angles between the planes and the frame's conditioning (from the
engine), and draws the nominal platform frame on the model. OK creates the
document's three-planes object in one undoable transaction.

The form is ``resources/ui/pick_planes.ui``. It fits FreeCAD's default Combo
View (264 px): each plane's field has a row of its own, under its button and
Clear, and shows the face first.
"""

import FreeCADGui
from PySide import QtGui

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.points import PLANE_NAMES
from ThreePlanesWorkbench.document import geometry, make_planes
from ThreePlanesWorkbench.engine.measure import frames
from ThreePlanesWorkbench.gui import overlays, preferences, selection
from ThreePlanesWorkbench.gui.forms import finder, load_form
from ThreePlanesWorkbench.gui.icons import icon
from ThreePlanesWorkbench.gui.picking_panel import PickingPanel
from ThreePlanesWorkbench.gui.styles import ERROR_STYLE, OK_STYLE, WARN_STYLE

#: colour of each picked face's normal arrow (the slot's colour in the panel too)
SLOT_COLOURS = {"alpha": (0.95, 0.75, 0.0), "beta": (0.85, 0.2, 0.85), "gamma": (0.0, 0.75, 0.8)}
#: the slot's colour darkened for its text in the panel (yellow on grey is hard to read)
TEXT_SHADE = 0.7


class PickPlanesPanel(PickingPanel):
    """The panel; ``form`` is its widget. ``slots[name]`` is ``(obj, sub)`` or None.

    With ``planes`` (a ThreePlanes::Planes object) the panel starts from its faces and
    OK re-picks them on that object instead of creating a new one.
    """

    def __init__(self, doc, planes=None):
        self.doc = doc
        self.planes = planes
        self.slots = {name: None for name in PLANE_NAMES}
        self.frame = None          # (4, 4) nominal mTp in the document frame, when valid
        self.created = None        # the document object made on accept
        self.gate = selection.PlanarFaceGate(on_refusal=self._show_refusal)
        self._build_form()
        view = FreeCADGui.getDocument(doc.Name).activeView() if FreeCADGui.getDocument(doc.Name) else None
        self.overlay = overlays.ViewOverlay(view) if view is not None and hasattr(view, "getSceneGraph") else None
        self.triad = overlays.Triad(size=preferences.get("TriadSize"), label="nominal platform frame")
        self.start_picking(self.gate)
        if planes is not None:
            for name in PLANE_NAMES:
                target, subs = getattr(planes, name.capitalize()) or (None, [])
                if target is not None and len(subs) == 1:
                    self.slots[name] = (target, subs[0])
                    self._show_slot(name)
        self._set_active(next((n for n in PLANE_NAMES if self.slots[n] is None), PLANE_NAMES[0]))
        self._validate()

    # -- widgets -------------------------------------------------------------
    def _build_form(self):
        """The form of ``resources/ui/pick_planes.ui``; the slots' colours, the room the
        labels keep and the connections are set here."""
        self.form = load_form("pick_planes")
        self.form.setWindowIcon(QtGui.QIcon(icon("ThreePlanes_PickPlanes")))
        find = finder(self.form)
        self.radio, self.fields, self.clear_buttons = {}, {}, {}
        group = QtGui.QButtonGroup(self.form)
        for name in PLANE_NAMES:
            radio = find(QtGui.QRadioButton, f"radio_{name}")
            r, g, b = (int(255 * TEXT_SHADE * c) for c in SLOT_COLOURS[name])
            radio.setStyleSheet(f"QRadioButton {{ color: rgb({r},{g},{b}); font-weight: bold; }}")
            radio.toggled.connect(lambda on, n=name: on and self._set_active(n))
            group.addButton(radio)
            clear = find(QtGui.QToolButton, f"clear_{name}")
            clear.clicked.connect(lambda checked=False, n=name: self.clear_slot(n))
            self.radio[name], self.clear_buttons[name] = radio, clear
            self.fields[name] = find(QtGui.QLineEdit, f"slot_{name}")
        self.angles_label = find(QtGui.QLabel, "angles")
        self.status_label = find(QtGui.QLabel, "status")
        self.refusal_label = find(QtGui.QLabel, "refusal")
        self.refusal_label.setStyleSheet(WARN_STYLE)
        self.refusal_label.hide()
        # Room reserved for the longest texts: the task box does not grow after it is shown.
        lines = self.form.fontMetrics().lineSpacing()
        self.angles_label.setMinimumHeight(7 * lines)
        self.status_label.setMinimumHeight(7 * lines)

    # -- selection -----------------------------------------------------------
    def _set_active(self, name):
        self.active = name
        if not self.radio[name].isChecked():
            self.radio[name].setChecked(True)

    def addSelection(self, doc_name, obj_name, sub, pnt=None):  # FreeCAD observer API
        if doc_name != self.doc.Name or not sub:
            return
        obj = self.doc.getObject(obj_name)
        if obj is None or selection.planar_face(obj, sub) is None:
            return
        self.set_slot(self.active, obj, sub)

    def _show_refusal(self, reason):
        """The gate refused an element: say why at once (not only at the next pick), under
        the status line, until a face is picked or a slot cleared."""
        self.refusal_label.setText(f"Refused: {reason}. Pick a planar face for "
                                   f"{self.active}.")
        self.refusal_label.show()

    def _clear_refusal(self):
        self.gate.last_refusal = ""
        self.refusal_label.clear()
        self.refusal_label.hide()

    def set_slot(self, name, obj, sub):
        """Fill slot ``name`` with face ``sub`` of ``obj`` and activate the next empty slot."""
        self._clear_refusal()
        self.slots[name] = (obj, sub)
        self._show_slot(name)
        empty = [n for n in PLANE_NAMES if self.slots[n] is None]
        if empty:
            self._set_active(empty[0])
        self._validate()

    def _show_slot(self, name):
        """The face first (a long object label is the part cut off), the whole as tooltip."""
        obj, sub = self.slots[name]
        field = self.fields[name]
        field.setText(f"{sub} of {obj.Label}")
        field.setCursorPosition(0)
        field.setToolTip(f"Plane {name}: {sub} of {obj.Label} ({obj.Name})")

    def clear_slot(self, name):
        self._clear_refusal()
        self.slots[name] = None
        self.fields[name].clear()
        self._set_active(name)
        self._validate()

    # -- validation and the frame drawn --------------------------------------
    def _planes(self):
        """{name: (point, outward normal)} of the filled slots, document frame."""
        found = {}
        for name, slot in self.slots.items():
            if slot is not None:
                try:
                    found[name] = geometry.outward_plane(*geometry.solid_face(*slot))
                except InputError as error:
                    raise InputError(f"plane {name}: {error}") from None
        return found

    def _validate(self):
        """Update the angles, the status line and the triad; True when the triple is usable."""
        self.frame = None
        try:
            planes = self._planes()
        except InputError as error:
            self._draw({}, None)
            self._status(f"Not usable: {error}", ERROR_STYLE)
            return False
        self._draw(planes, None)
        self.angles_label.setText("")
        missing = [n for n in PLANE_NAMES if n not in planes]
        if missing:
            self._status(f"Pick {', '.join(missing)}.", "")
            return False
        args = [v for n in PLANE_NAMES for v in planes[n]]
        geometry = frames.frame_geometry(*(planes[n][1] for n in PLANE_NAMES))
        self.angles_label.setText(
            "Angles between the planes:\n"
            "  alpha-beta {angle_ab:.2f}\u00b0\n"
            "  beta-gamma {angle_bg:.2f}\u00b0\n"
            "  alpha-gamma {angle_ag:.2f}\u00b0\n"
            "  gamma out of the alpha-beta normals' plane {out_of_plane:.2f}\u00b0\n"
            "Condition number {condition:.2f} (1 = orthogonal corner)".format(
                **{k: float(v) for k, v in geometry.items()}))
        diagnostics = Diagnostics()
        try:
            self.frame = frames.platform_frame(*args, diagnostics=diagnostics)
        except InputError as error:
            self._status(f"Not usable: {error.message}", ERROR_STYLE)
            return False
        if diagnostics:
            self._status("Warning: " + "; ".join(diagnostics.messages()), WARN_STYLE)
        else:
            self._status("The three planes define the platform frame (drawn on the model).",
                         OK_STYLE)
        self._draw(planes, self.frame)
        return True

    def _status(self, text, style):
        self.status_label.setText(text)
        self.status_label.setStyleSheet(style)

    def _draw(self, planes, frame):
        """The picked faces' outward normals, and the nominal frame once it is known."""
        if self.overlay is None:
            return
        self.overlay.clear()
        size = preferences.get("TriadSize")
        for name, (point, normal) in planes.items():
            self.overlay.add(overlays.Arrow(point, normal, 0.6 * size, SLOT_COLOURS[name]))
        if frame is not None:
            self.triad.set_transform(frame)
            self.triad.set_size(size)
            self.overlay.add(self.triad)

    # -- task dialog API -----------------------------------------------------
    def accept(self):
        if not self._validate():
            QtGui.QApplication.beep()
            return False
        faces = [self.slots[n] for n in PLANE_NAMES]
        try:
            if self.planes is not None:
                self.created = make_planes.set_planes(self.planes, *faces)
            else:
                self.created = make_planes.make_planes(self.doc, *faces)
        except InputError as error:
            self._status(f"Not created: {error}", ERROR_STYLE)
            return False
        self._close()
        return True

