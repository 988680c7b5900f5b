"""The nominal a new session starts from: the default robot, a Robot bound to the CAD model,
or a SPEC JSON file; one combo box (and its "..." button) that the panels share. Where the
moves are computed (Drive the robot), a calibration Result of the document is offered too:
driving with it is the "after" run of a verification.

A Robot of the document (``ThreePlanes::Robot``) is offered first when there
is one: the user defined it for this model, and a session made from it
records it and takes its current nominal at each calibration
(``document.make_session.nominal_from_robot``). A JSON file is chosen with "..." and
then listed by its name (the whole path in the tooltip).
"""

import os

from PySide import QtCore, QtGui

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.document import kinds, session_contents
from ThreePlanesWorkbench.document.objects import ResultProxy
from ThreePlanesWorkbench.document.robot_object import ROBOT_TYPE, robot_nominal
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters

DEFAULT_SOURCE = "embedded default robot"
RESULT_TYPE = ResultProxy.Type


class NominalChoice:
    """``combo`` and ``button`` (put them in a row), and what they choose.

    A form loaded from a ``.ui`` file gives its own ``combo`` and ``button`` (named
    ``nominalChoice`` and ``nominalButton`` there), which this sets up; else they are made.

    Items carry ``"default:"``, ``"robot:<object name>"`` or ``"file:<path>"``, and
    ``"session:<object name>"`` once a session of the document decides (:meth:`set_session`);
    with ``offer_results``, ``"result:<object name>"`` for each Result of the document.
    """

    def __init__(self, doc, parent=None, session=None, offer_results=False, combo=None,
                 button=None):
        self.doc = doc
        self.session = None
        self.offer_results = offer_results
        self.combo = combo if combo is not None else QtGui.QComboBox(parent)
        self.combo.setObjectName("nominalChoice")
        self.combo.setSizeAdjustPolicy(QtGui.QComboBox.AdjustToMinimumContentsLengthWithIcon)
        self.combo.setMinimumContentsLength(8)
        self.combo.setToolTip("The nominal robot of the new session: a Robot bound to the CAD "
                              "model (Define the robot), the embedded default robot, or a "
                              "parameters JSON file (...)")
        self.button = button if button is not None else QtGui.QToolButton(parent)
        self.button.setText("...")
        self.button.setToolTip("Choose a nominal parameters JSON file (SPEC schema)")
        self.button.clicked.connect(self.choose_file)
        for robot in kinds.find(doc, ROBOT_TYPE):
            self.combo.addItem(robot.Label, f"robot:{robot.Name}")
            self.combo.setItemData(self.combo.count() - 1,
                                   f"Robot {robot.Label}: the nominal bound to the CAD model",
                                   QtCore.Qt.ToolTipRole)
        self.combo.addItem("Default robot", "default:")
        for result in kinds.find(doc, RESULT_TYPE) if offer_results else []:
            self.combo.addItem(f"{result.Label} (calibrated)", f"result:{result.Name}")
            self.combo.setItemData(self.combo.count() - 1,
                                   f"The parameters calibrated in {result.Label} (method "
                                   f"{result.Method}, {len(result.PosesUsed)} poses)",
                                   QtCore.Qt.ToolTipRole)
        self.combo.setCurrentIndex(0)
        if session is not None:
            self.set_session(session)

    def set_session(self, session):
        """The document's session decides (the robot panel drives with its nominal): it is
        listed first, chosen, and the choice is closed."""
        self.session = session
        if self.combo.findData(f"session:{session.Name}") < 0:
            self.combo.insertItem(0, session.Label, f"session:{session.Name}")
            self.combo.setItemData(0, f"The nominal of {session.Label} "
                                      f"({session.NominalSource or 'no source given'})",
                                   QtCore.Qt.ToolTipRole)
        self.combo.setCurrentIndex(0)
        if self.offer_results and self.combo.findData("result:", QtCore.Qt.UserRole,
                                                      QtCore.Qt.MatchStartsWith) >= 0:
            # The session's nominal, or one of its Results: nothing else.
            for index in reversed(range(self.combo.count())):
                if self.combo.itemData(index).split(":")[0] in ("robot", "default", "file"):
                    self.combo.removeItem(index)
            self.button.setEnabled(False)
        else:
            self.set_enabled(False)

    def set_enabled(self, enabled):
        self.combo.setEnabled(enabled)
        self.button.setEnabled(enabled)

    def choose_file(self):
        path, _ = QtGui.QFileDialog.getOpenFileName(self.combo, "Nominal robot parameters",
                                                    "", "Robot parameters (*.json)")
        if path:
            self.set_file(path)

    def set_file(self, path):
        """List the JSON file ``path`` (by its name) and choose it."""
        index = self.combo.findData(f"file:{path}")
        if index < 0:
            self.combo.addItem(os.path.basename(path), f"file:{path}")
            index = self.combo.count() - 1
            self.combo.setItemData(index, path, QtCore.Qt.ToolTipRole)
        self.combo.setCurrentIndex(index)
        self.combo.setToolTip(path)

    def set_robot(self, robot):
        """Choose the Robot object ``robot``."""
        self.combo.setCurrentIndex(self.combo.findData(f"robot:{robot.Name}"))

    def choice(self):
        """``(kind, value)``: ``("default", "")``, ``("robot", name)``, ``("file", path)`` or
        ``("session", name)``."""
        kind, _, value = (self.combo.currentData() or "default:").partition(":")
        return kind, value

    def session_arguments(self):
        """Keyword arguments of ``make_session.make_session`` for the choice: ``nominal``,
        ``robot``, ``nominal_source``. Raises InputError (a bad file, a Robot failing a check)."""
        kind, value = self.choice()
        if kind == "session":
            raise InputError(f"{self.session.Label} exists: its nominal is the session's")
        if kind == "robot":
            return {"nominal": None, "robot": self.doc.getObject(value), "nominal_source": ""}
        if kind == "result":
            result = self.doc.getObject(value)
            return {"nominal": session_contents.result_parameters(result), "robot": None,
                    "nominal_source": f"{result.Label} of {self.doc.Name}"}
        if kind == "file":
            return {"nominal": read_parameters(value), "robot": None,
                    "nominal_source": value}
        return {"nominal": default_nominal(), "robot": None, "nominal_source": DEFAULT_SOURCE}

    def nominal(self):
        """The chosen nominal :class:`RobotParameters`: a Robot's current one; a session's
        own, or its Robot's current one when it was made from a Robot."""
        kind, value = self.choice()
        if kind == "session":
            session = self.doc.getObject(value)
            robot = getattr(session, "Robot", None)
            return (robot_nominal(robot) if robot is not None
                    else session_contents.session_nominal(session))
        if kind == "robot":
            return robot_nominal(self.doc.getObject(value))
        return self.session_arguments()["nominal"]

    def robot_nominal(self):
        """The nominal of the robot itself (a simulator's twin is built from it): as
        :meth:`nominal`, but a Result chosen counts as the session's nominal (or the
        default robot without a session)."""
        if self.choice()[0] != "result":
            return self.nominal()
        if self.session is not None:
            robot = getattr(self.session, "Robot", None)
            return (robot_nominal(robot) if robot is not None
                    else session_contents.session_nominal(self.session))
        return default_nominal()

