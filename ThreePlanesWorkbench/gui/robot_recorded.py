"""The Drive the robot panel's last step: the recorded poses into the document's session.

One undoable transaction through the document layer; asks first when the
session holds measurements (replace them, or add to them) and says which
calibration results the replaced measurements leave stale.
"""

import numpy as np

from ThreePlanesWorkbench.document import (calibration_sessions, changes, kinds, make_measurements,
                                           make_session)
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.gui.styles import ERROR_STYLE, OK_STYLE, WARN_STYLE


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
            held = calibration_sessions.measurements_of(session)
            if held:
                stale = [r.Label for r in calibration_sessions.results_of(session)]
                results = (f" and {len(stale)} calibration result(s) computed from them "
                           f"({', '.join(stale)}), which stay (marked stale)"
                           if stale else "")
                clash = sorted({m.Pose for m in held} & set(records))
                # said before the choice, with the way out (the refusal would say it after)
                refused = (f"\n\n{session.Label} has {make_measurements.poses_text(clash)} "
                           f"of these already: Add would be refused. Replace them, or plan and "
                           f"run poses numbered after {max(m.Pose for m in held)}."
                           if clash else "")
                choice = self.ask(
                    "Add the recorded poses",
                    f"{session.Label} holds {len(held)} measured pose(s){results}.\n\n"
                    f"Replace: its measurements become the {len(records)} recorded poses of "
                    f"{self.journal.path}.\nAdd: the recorded poses join them (their pose "
                    f"numbers must be new).{refused}",
                    [("replace", "Replace"), ("add", "Add")])
                if choice is None:
                    self._status("Not added: the session's measurements are unchanged.",
                                 WARN_STYLE)
                    return
                replace = choice == "replace"
        # Named for what it does: the undo stack says what Undo takes back.
        title = (f"New session with {len(records)} recorded poses" if session is None else
                 f"{'Replace' if replace else 'Add'} {len(records)} recorded poses "
                 f"{'in' if replace else 'to'} {session.Label}")
        try:
            with changes.transaction(self.doc, title):
                if session is None:
                    planes = kinds.find(self.doc, "ThreePlanes::Planes")
                    chosen = self.nominal_choice.session_arguments()
                    robot = chosen["robot"]
                    session = make_session.make_session(
                        self.doc, chosen["nominal"], robot=robot,
                        planes=robot.Planes if robot is not None else (planes[0] if planes
                                                                       else None),
                        nominal_source=chosen["nominal_source"])
                self.imported = make_measurements.import_measurements(
                    session, measurements, motors, replace=replace,
                    motors_source=self.journal.path)
        except InputError as error:
            self._status(f"Not added: {error}", ERROR_STYLE)
            return
        for measurement in self.imported:
            measurement.Visibility = False
        self.doc_session = session
        self.nominal_choice.set_session(session)  # from now on the session's nominal drives
        if replace and stale:
            self._status(f"{len(records)} poses replace the measurements of {session.Label}. "
                         f"{', '.join(stale)} was calibrated from the "
                         f"replaced measurements: calibrate again.", WARN_STYLE)
        else:
            self._status(f"{len(records)} poses added to {session.Label} "
                         f"({len(self.imported)} measured poses now).", OK_STYLE)

