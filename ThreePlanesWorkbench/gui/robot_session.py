"""The Drive the robot panel's measurement session: run the poses, record, pause, resume.

``usecases.drive.DriveSession`` does the work (the loop the command line
runs too: each recorded pose is on disk before the next move), as jobs of the
panel's worker. Run with a journal that exists asks: resume it (its own plan) or
start a new journal (``usecases.session_files`` names it). Probe points of
each pose come from the CMM box (:mod:`.robot_cmm`): a live CMM over I++ DME,
else the digital twin when the simulator is used, else the session pauses and
the panel asks for the CMM's file of that pose. Pause finishes the pose in
progress, then waits; STOP (:mod:`.robot_controller`) halts the robot at once,
the pose not recorded; a fault stops the robot and pauses the session. Resume
reconnects and goes on where it stopped.
"""

import os

from PySide import QtGui

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.gui import preferences
from ThreePlanesWorkbench.gui.styles import ERROR_STYLE, WARN_STYLE
from ThreePlanesWorkbench.motion.cmm import TwinSource
from ThreePlanesWorkbench.motion.faults import MotionFault
from ThreePlanesWorkbench.motion.journal import Journal
from ThreePlanesWorkbench.usecases import drive, session_files
from ThreePlanesWorkbench.usecases.session_plan_files import plan_session_poses


class SessionJobs:
    """Part of :class:`~.panel_robot.DriveRobotPanel`: its session's journal and run."""

    def choose_poses(self):
        path, _ = QtGui.QFileDialog.getOpenFileName(self.form, "Planned poses", "",
                                                    "CSV (*.csv);;All files (*)")
        if path:
            self.poses_edit.setText(path)

    def choose_journal(self):
        # No overwrite question: Run asks what to do with a journal that exists.
        path, _ = QtGui.QFileDialog.getSaveFileName(
            self.form, "Session journal", self.journal_edit.text().strip(),
            "Session journal (*.jsonl);;All files (*)",
            options=QtGui.QFileDialog.DontConfirmOverwrite)
        if path:
            self.journal_edit.setText(path)

    def _journal_path(self):
        """The journal field, as an absolute path (:func:`session_files.journal_path`)."""
        return session_files.journal_path(self.journal_edit.text())

    def choose_points(self):
        path, _ = QtGui.QFileDialog.getOpenFileName(self.form, f"Probe points of pose "
                                                    f"{self.waiting_pose}", "",
                                                    "CMM files (*.csv *.dmi *.dmo *.qif);;All (*)")
        if path:
            self.give_points(path)

    def _new_journal(self, path):
        """Create the journal ``path`` from the poses of the Poses field (InputError)."""
        poses_path = session_files.check_new_journal(path, self.poses_edit.text())
        header = plan_session_poses(self.nominal(), self.limits(), poses_path, port=self.port,
                                    dialect=self.dialect_combo.currentText())
        # The origin the moves are made from, kept for resume (as the command line does).
        return drive.start_journal(path, header, self.controller)

    def _take_journal_origin(self, journal):
        """Make the journal's origin the controller's (its moves were made from it), and
        show it in the Origin field; InputError when the field gives another one."""
        controller = self.controller
        if not hasattr(controller, "set_origin"):
            return
        given = controller.origin if getattr(controller, "origin_given", False) else None
        origin = drive.journal_origin(journal, given, what="the Origin field",
                                      remedy="Disconnect, empty the field (or give that "
                                             "origin), Connect")
        if origin is None:
            return
        controller.set_origin(origin)
        self.origin_edit.setText(",".join(f"{v:g}" for v in origin))

    def _existing_journal(self, path):
        """Ask what to do with the journal ``path`` that exists: ``(journal, note)`` to run,
        or None when not run (the status line says why)."""
        journal = Journal.open(path)
        plan = journal.plan()
        recorded = journal.recorded()
        planned_from = journal.header.get("options", {}).get("poses_file")
        new_path = session_files.free_journal_path(path)
        poses_path = self.poses_edit.text().strip()
        choice = self.ask(
            "The journal exists",
            f"The journal {path} exists: {len(recorded)} of its {len(plan)} poses are "
            f"recorded" + (f" (planned from {planned_from})" if planned_from else "") + ".\n\n"
            f"Resume it: its own plan, the poses not recorded yet"
            + (f" (the Poses field {poses_path} is not used)" if poses_path else "") + ".\n"
            f"New journal: start {new_path} with the poses of the Poses field.",
            [("resume", "Resume it"), ("new", "New journal")])
        if choice == "resume":
            return journal, (f"Resuming {path} ({len(recorded)} of {len(plan)} poses "
                             f"recorded; its own plan). ")
        if choice == "new":
            self.journal_edit.setText(new_path)
            return self._new_journal(new_path), ""
        self._status(f"Not started: the journal {path} exists; resume it or choose another "
                     f"file.", WARN_STYLE)
        return None

    def run_session(self):
        """Run every pending pose of the journal of the Journal field: a new journal from the
        Poses field, or, when it exists, as the user answers (resume it or a new journal)."""
        note = ""
        try:
            path = self._journal_path()
            if os.path.exists(path):
                chosen = self._existing_journal(path)
                if chosen is None:
                    return
                journal, note = chosen
                self._take_journal_origin(journal)
            else:
                if self.controller is not None:  # refused before a journal is written
                    self.controller.check_setup(self.limits().stroke)
                journal = self._new_journal(path)
            session = drive.DriveSession(journal, self.controller, feed=preferences.get("Feed"))
        except (InputError, OSError, MotionFault) as error:
            self._status(f"Cannot start: {error}", ERROR_STYLE)
            return
        self.remember_journal(journal.path)
        self.journal, self.session = journal, session
        self._status(note + "Running...")
        self._continue()

    def _continue(self):
        """Go on with the pending poses on the worker (``DriveSession.run``): drive, show
        where the robot is, measure (twin, live CMM) or wait for the CMM file, record;
        then say what ended the run (done, paused, stopped, a fault)."""
        self.stop_pressed = False  # a STOP of an earlier run is not this run's ending
        session = self.session
        live = self.cmm.live()
        if live:
            try:
                settings = self.cmm.settings()
            except InputError as error:
                session.mark_paused()  # Resume once the fields are right
                self._status(f"Cannot measure: {error}", ERROR_STYLE)
                self._update_buttons()
                return
            targets = [p.target for p in session.journal.plan()]
        elif self.twin is not None:
            session.source = TwinSource(self.twin)

        def job(report):
            def reached(pose, h_read):
                report("position", h_read.tolist())
                report("state", f"at pose {pose}")
            if live:
                try:  # homed, tool and radius before the first move
                    session.source = self.cmm.prepare(settings, targets,
                                                      session.journal.path + ".log", report)
                except InputError:
                    session.mark_paused()  # Resume tries again
                    raise
            result = session.run(
                on_progress=lambda fraction, message: report("progress", (fraction, message)),
                on_move=lambda pose: report("state", f"moving to pose {pose}"),
                on_reached=reached,
                on_recorded=(lambda pose: report("cmm", self.cmm.state())) if live else None)
            if result.state == drive.DONE:
                self._report_state(report)
                report("done", result.message())
            elif result.state == drive.WAITING:
                report("need_points", result.pose)
            elif result.state == drive.PAUSED:
                self._report_state(report, " (paused)")
                report("paused", result.message())
            else:  # stopped or a fault: the robot was stopped; where is it?
                report("paused", result.message())
                self._report_after_fault(report)
        self.worker.submit("session", job)

    def give_points(self, path):
        """The CMM file of the pose the session waits for: record it, go on (or stay paused
        when Pause was pressed meanwhile)."""
        pose = self.waiting_pose
        try:
            measurements = read_points(path)
            measurements.require_planes()
            paused = self.session.give_points(measurements)
        except InputError as error:
            self._status(f"Pose {pose} not recorded: {error}", ERROR_STYLE)
            return
        self.waiting_pose = None
        if paused:
            self._on_report("paused", f"Paused after pose {pose}.")
            return
        self._continue()

    def confirm_position(self, why):
        """A resumed session refused to move (a reset or power loss may have lost the
        robot's position): go on only when the user says the robot is where the controller
        reports it (journaled), else stay paused."""
        text = why.split("; home it")[0]
        self._status(f"Not resumed: {text}.", WARN_STYLE)
        chosen = self.ask("Robot position in doubt",
                          f"{text[0].upper()}{text[1:]}.\n\nHome the machine, or check that "
                          f"the robot is where the controller reports it.",
                          [("confirm", "The robot is there")])
        if chosen != "confirm" or self.session is None:
            return
        session = self.session
        self.worker.submit("confirm position",
                           lambda report: session.check_position(confirm=True))
        self._status("Running...")
        self._continue()

    def pause(self):
        """Pause: finish the pose in progress (moved, measured, recorded), then wait for
        Resume. Unlike STOP, nothing is halted."""
        if self.session is not None:
            self.session.pause()
            self._status("Pausing: the pose in progress is finished (measured and "
                         "recorded), then the session waits for Resume.", WARN_STYLE)

    def resume(self):
        """Reconnect (the link may have dropped) and go on with the pending poses."""
        port, dialect = self.port, self.dialect_combo.currentText()
        if self.cmm.live() and not self.cmm.offer_clear(self.cmm.last_error or
                                                        self.session.last_fault):
            self._status("Not resumed: the CMM still holds its error.", WARN_STYLE)
            return

        # the session's moves are made from its journal's origin, else the field's
        journal = self.session.journal
        try:
            origin = (self.origin_choice()
                      if journal.header.get("options", {}).get("origin") is None
                      else drive.journal_origin(journal))
        except InputError as error:
            self._status(f"Not resumed: {error}", ERROR_STYLE)
            return

        self.stop_pressed = False

        def job(report):
            if self.controller is not None:
                self.controller.close()
            self.controller = self._open(port, dialect, origin)
            self.session.reconnect(self.controller)
            self._report_state(report, f" (reconnected to {port})")
        self.worker.submit("reconnect", job)
        self._continue()

