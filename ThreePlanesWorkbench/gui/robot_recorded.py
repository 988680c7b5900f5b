"""The Drive the robot panel's last step: the recorded poses into the document's session.

One undoable transaction through the document layer
(:func:`~ThreePlanesWorkbench.document.make_measurements.add_to_session`); asks first
when the session holds measurements (replace them, or add to them), in the words of
:mod:`~ThreePlanesWorkbench.usecases.pose_import_words`.
"""

import numpy as np

from ThreePlanesWorkbench.document import calibration_sessions, make_measurements
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.gui.styles import ERROR_STYLE, OK_STYLE, WARN_STYLE
from ThreePlanesWorkbench.usecases import pose_import_words


class RecordedPoses:
    """Part of :class:`~.panel_robot.DriveRobotPanel`: Add poses to document."""

    def import_recorded(self):
        """Add the journal's poses to the document's session (one undoable transaction);
        asks first when the session holds measurements: replace them, or add to them."""
        records = self.journal.recorded()
        motors = {pose: np.asarray(r["h_read"], float) for pose, r in records.items()}
        measurements = self.journal.measurements()
        session = self.doc_session
        replace, stale = True, []
        if session is not None and session.Document is self.doc:
            held = [m.Pose for m in calibration_sessions.measurements_of(session)]
            if held:
                stale = [r.Label for r in calibration_sessions.results_of(session)]
                choice = self.ask(
                    pose_import_words.ADD_RECORDED_TITLE,
                    pose_import_words.add_recorded_question(session.Label, held, stale,
                                                            list(records), self.journal.path),
                    pose_import_words.ADD_RECORDED_CHOICES)
                if choice is None:
                    self._status(pose_import_words.NOT_ADDED_TEXT, WARN_STYLE)
                    return
                replace = choice == "replace"
        title = pose_import_words.add_recorded_title(
            None if session is None else session.Label, len(records), replace)
        try:
            nominal = self.nominal_choice.session_arguments() if session is None else None
            session, self.imported = make_measurements.add_to_session(
                self.doc, session, nominal, measurements, motors, replace=replace,
                motors_source=self.journal.path, title=title)
        except InputError as error:
            self._status(f"Not added: {error}", ERROR_STYLE)
            return
        for measurement in self.imported:
            measurement.Visibility = False
        self.doc_session = session
        self.nominal_choice.set_session(session)  # from now on the session's nominal drives
        text, warning = pose_import_words.add_recorded_outcome(
            session.Label, len(records), len(self.imported), stale if replace else [])
        self._status(text, WARN_STYLE if warning else OK_STYLE)
