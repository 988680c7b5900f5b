"""Drive-robot panel, session handling on the simulator (tpsim:// URL): a journal that
exists is resumed or renewed only as the user answers, and its plan file is never
overwritten; STOP in a session shows where the robot stopped and one Resume finishes;
adding the recorded poses asks before replacing the session's measurements; the
journal is per document; the panel fits the task dock's default width (264 px on FreeCAD 0.20 and 1.0)."""
import os
import shutil
import tempfile
import unittest

import FreeCAD
import numpy as np

from PySide import QtCore, QtGui

from tpgui_helpers import (DriveRobotPanelCase, answer, cut_widgets, events, save_panel,
                           task_view, wait_until)


def journal_story(path):
    """The journal's records as short words: pose3, fault4, resume, ... (the move record
    written before each move is left out)."""
    from ThreePlanesWorkbench.motion.journal import Journal
    return [r["record"] + str(r.get("pose", "")) for r in Journal.open(path).records
            if r["record"] != "move"]


class TestRobotPanelSessions(DriveRobotPanelCase, unittest.TestCase):
    folder_prefix = "tp-gui-robot-session-"
    document_name = "TpRobotSession"

    def connect(self, name, options="time_factor=0.02"):
        self.sims.add(name)
        self.panel.port_combo.setEditText(f"tpsim://{name}?{options}")
        self.panel.connect_button.click()
        self.settle()
        self.assertIsNotNone(self.panel.controller, self.panel.status_label.text())

    def poses_file(self, name, count, first=0, seed=2):
        """A poses CSV: home, then ``count - 1`` random poses reachable by the nominal."""
        from ThreePlanesWorkbench.engine.simulate.twin import make_twin
        from ThreePlanesWorkbench.formats.tables import write_poses
        poses = np.vstack([np.zeros(6), make_twin(seed=0).random_poses(
            count - 1, translation=5.0, rotation=2.0, rng=np.random.default_rng(seed))])
        path = os.path.join(self.folder, name)
        write_poses(path, np.arange(first, first + count), poses)
        return path

    def shown_position(self):
        return np.array([float(label.text()) for label in self.panel.position_labels])

    # -- the session's journal: an existing one, the document's own -------------------
    def test_an_existing_journal_runs_only_as_answered_and_keeps_its_plan_file(self):
        from ThreePlanesWorkbench.usecases.session_files import plan_path_of
        from ThreePlanesWorkbench.motion import simulator
        journal = os.path.join(self.folder, "session é.jsonl")
        own_plan = plan_path_of(journal)            # the file Plan poses would write
        shutil.copy(self.poses_file("four.csv", 4), own_plan)
        with open(own_plan, "rb") as f:
            own_plan_bytes = f.read()
        panel = self.open_panel()
        panel.journal_edit.setText(journal)
        panel.poses_edit.setText(own_plan)
        self.connect("gui-journal")
        panel.run_button.click()
        self.settle()
        self.assertIn("All 4 poses recorded", panel.status_label.text())
        story = journal_story(journal)
        # The next panel on the document proposes the same journal: it can be resumed.
        panel = self.open_panel()
        self.assertEqual(panel.journal_edit.text(), journal)
        self.connect("gui-journal")
        moves = simulator.named("gui-journal").moves
        panel.poses_edit.setText(self.poses_file("six.csv", 6, seed=3))
        # Cancel: nothing runs, nothing written.
        asked = answer("Cancel")
        panel.run_button.click()
        self.settle()
        self.assertEqual(len(asked), 1, asked)
        self.assertIn("4 of its 4 poses are recorded", asked[0])
        self.assertIn(f"planned from {own_plan}", asked[0])
        self.assertIn("Not started: the journal", panel.status_label.text())
        self.assertIsNone(panel.session)
        self.assertEqual(journal_story(journal), story)
        # Resume it: its own plan; the poses field's 6 poses are not driven.
        asked = answer("Resume it")
        panel.run_button.click()
        self.settle()
        self.assertEqual(len(asked), 1, asked)
        self.assertIn("All 4 poses recorded", panel.status_label.text())
        self.assertEqual(simulator.named("gui-journal").moves, moves)
        self.assertEqual(journal_story(journal), story)
        # New journal: the 6 poses go into a journal of their own next to it.
        panel = self.open_panel()
        self.connect("gui-journal")
        panel.poses_edit.setText(os.path.join(self.folder, "six.csv"))
        asked = answer("New journal")
        panel.run_button.click()
        self.settle()
        self.assertEqual(len(asked), 1, asked)
        second = os.path.join(self.folder, "session é-2.jsonl")
        self.assertEqual(panel.journal_edit.text(), second)
        self.assertIn(f"All 6 poses recorded in {second}", panel.status_label.text())
        self.assertEqual(sorted(panel.journal.recorded()), list(range(6)))
        self.assertEqual(journal_story(journal), story)
        # Plan poses next to a journal that exists: a new journal name, the old plan kept.
        panel = self.open_panel()
        panel.journal_edit.setText(journal)
        panel.plan_count_spin.setValue(4)
        panel.plan_button.click()
        self.settle(timeout=120)
        third = os.path.join(self.folder, "session é-3.jsonl")
        self.assertEqual(panel.journal_edit.text(), third, panel.status_label.text())
        self.assertEqual(panel.poses_edit.text(), plan_path_of(third))
        self.assertTrue(os.path.exists(plan_path_of(third)))
        self.assertIn(f"this plan is for a new journal, {third}", panel.status_label.text())
        with open(own_plan, "rb") as f:
            self.assertEqual(f.read(), own_plan_bytes)
        self.assertEqual(journal_story(journal), story)
        # A new journal name whose poses file another journal was planned from ("New
        # journal" above ran six.csv; here: a journal run from fresh-poses.csv).
        fresh_plan = shutil.copy(os.path.join(self.folder, "six.csv"),
                                 os.path.join(self.folder, "fresh-poses.csv"))
        panel = self.open_panel()
        self.connect("gui-journal")
        panel.journal_edit.setText(os.path.join(self.folder, "other.jsonl"))
        panel.poses_edit.setText(fresh_plan)
        panel.run_button.click()
        self.settle()
        self.assertIn("All 6 poses recorded", panel.status_label.text())
        panel = self.open_panel()
        panel.journal_edit.setText(os.path.join(self.folder, "fresh.jsonl"))  # not a journal
        panel.plan_count_spin.setValue(4)
        panel.plan_button.click()
        self.settle(timeout=120)
        self.assertEqual(panel.journal_edit.text(), os.path.join(self.folder, "fresh-2.jsonl"))
        self.assertIn(f"was planned from {fresh_plan}", panel.status_label.text())
        with open(fresh_plan, "rb") as f, open(os.path.join(self.folder, "six.csv"), "rb") as g:
            self.assertEqual(f.read(), g.read())
        # A poses file with no journal beside it (its journal kept elsewhere): kept too.
        lonely = os.path.join(self.folder, "lonely.jsonl")
        lonely_plan = shutil.copy(os.path.join(self.folder, "six.csv"), plan_path_of(lonely))
        panel = self.open_panel()
        panel.journal_edit.setText(lonely)
        panel.plan_count_spin.setValue(4)
        panel.plan_button.click()
        self.settle(timeout=120)
        self.assertEqual(panel.journal_edit.text(), os.path.join(self.folder, "lonely-2.jsonl"))
        self.assertIn(f"The poses file {lonely_plan} exists", panel.status_label.text())
        with open(lonely_plan, "rb") as f, open(os.path.join(self.folder, "six.csv"), "rb") as g:
            self.assertEqual(f.read(), g.read())

    def test_the_default_journal_is_the_documents_own(self):
        from ThreePlanesWorkbench.usecases.session_files import SESSIONS_FOLDER
        first = self.open_panel().journal_edit.text()
        other = FreeCAD.newDocument("TpRobotSession")  # same label, another document
        try:
            second = self.open_panel(other).journal_edit.text()
        finally:
            self.panel.reject()
            events()
            FreeCAD.closeDocument(other.Name)
        folder = os.path.join(FreeCAD.getUserAppDataDir(), SESSIONS_FOLDER)
        for path in (first, second):
            self.assertEqual(os.path.dirname(path), folder)
            self.assertFalse(os.path.exists(path))
            self.assertFalse(path.startswith(tempfile.gettempdir()))
        self.assertNotEqual(first, second)
        # a name taken (a journal of an earlier FreeCAD run of a document of that name)
        # is not proposed again
        os.makedirs(folder, exist_ok=True)
        with open(first, "w") as f:
            f.write("taken\n")
        try:
            self.assertNotEqual(self.open_panel().journal_edit.text(), first)
        finally:
            os.remove(first)
        # a saved document: next to its file
        self.doc.saveAs(os.path.join(self.folder, "cell 3.FCStd"))
        self.assertEqual(self.open_panel().journal_edit.text(),
                         os.path.join(self.folder, "cell 3-session.jsonl"))

    # -- STOP in a session, and one resume --------------------------------------------
    def test_stop_in_a_session_shows_where_it_stopped_and_one_resume_finishes(self):
        from ThreePlanesWorkbench.gui import preferences
        from ThreePlanesWorkbench.motion import simulator
        panel = self.open_panel()
        journal = os.path.join(self.folder, "stop.jsonl")
        panel.journal_edit.setText(journal)
        panel.poses_edit.setText(self.poses_file("five.csv", 5))
        # Real time and 300 mm/min: a move of a few mm takes about a second.
        self.connect("gui-stop-session", "time_factor=1")
        sim = simulator.named("gui-stop-session")
        old_feed = preferences.get("Feed")
        preferences.put("Feed", 300.0)
        self.addCleanup(preferences.put, "Feed", old_feed)
        panel.run_button.click()
        # STOP while the move to pose 2 is under way
        self.assertTrue(wait_until(lambda: panel.journal is not None and
                                   len(panel.journal.recorded()) == 2 and sim.is_moving(),
                                   timeout=30))
        events()
        self.assertEqual(panel.state_label.text(), "moving to pose 2")
        # The readouts leave pose 1's read-back and follow the move (live, every 0.1 s).
        reached_1 = np.asarray(panel.journal.recorded()[1]["h_read"])
        self.assertTrue(wait_until(lambda: np.max(np.abs(np.asarray(self.shown_position())
                                                          - reached_1)) > 0.01, timeout=5))
        self.assertTrue(sim.is_moving())
        panel.stop_button.click()
        # STOP says what it does, unlike Pause: halt now, the position read back
        self.assertEqual(panel.status_label.text(), "STOP sent: the robot halts now; where it "
                         "stopped is read back from the controller.")
        self.settle(timeout=30)
        self.assertEqual(panel.status_label.text(), "Stopped during pose 2 (STOP button): "
                         "motion halted, position read back; pose 2 is not recorded. Resume "
                         "drives it again.")
        self.assertFalse(sim.is_moving())
        # Shown: the controller's state and position read after the stop, mid-move.
        self.assertEqual(panel.state_label.text(), "Idle (after the stop)")
        stopped = sim.position()
        np.testing.assert_allclose(self.shown_position(), stopped, atol=1e-3)
        target = panel.session.journal.plan()[2].h
        start = np.array(panel.journal.recorded()[1]["h_read"])
        self.assertGreater(np.abs(stopped - target).max(), 0.05)
        self.assertGreater(np.abs(stopped - start).max(), 0.05)
        save_panel(panel.form, "robot-session-stopped-264.png")
        self.assertTrue(panel.resume_button.isEnabled())
        panel.resume_button.click()
        self.settle(timeout=60)
        self.assertIn("All 5 poses recorded", panel.status_label.text())
        self.assertEqual(journal_story(journal), ["pose0", "pose1", "fault2", "resume",
                                                  "pose2", "pose3", "pose4"])
        np.testing.assert_allclose(self.shown_position(), panel.journal.recorded()[4]["h_read"],
                                   atol=1e-3)
        self.assertTrue(panel.state_label.text().startswith("Idle"), panel.state_label.text())

    # -- the recorded poses added to the document -------------------------------------
    def test_adding_the_recorded_poses_asks_before_replacing_measurements(self):
        from ThreePlanesWorkbench.document import calibration_sessions
        panel = self.open_panel()
        panel.journal_edit.setText(os.path.join(self.folder, "first.jsonl"))
        panel.poses_edit.setText(self.poses_file("three.csv", 3))
        self.connect("gui-add")
        panel.run_button.click()
        self.settle()
        # A new session: no question (a question box would get this answer at once).
        asked = answer("Cancel", tries=10)
        panel.import_button.click()
        wait_until(lambda: False, timeout=0.4)  # the unused answer runs out
        session = panel.doc_session
        poses = lambda: [m.Pose for m in calibration_sessions.measurements_of(session)]
        self.assertEqual(poses(), [0, 1, 2])
        self.assertEqual(asked, [])
        # a second session, poses 10..12, into the same document session
        panel = self.open_panel()
        panel.journal_edit.setText(os.path.join(self.folder, "second.jsonl"))
        panel.poses_edit.setText(self.poses_file("ten.csv", 3, first=10, seed=4))
        self.connect("gui-add")
        panel.run_button.click()
        self.settle()
        for button, expected in (("Cancel", [0, 1, 2]), ("Add", [0, 1, 2, 10, 11, 12]),
                                 ("Replace", [10, 11, 12])):
            held = len(poses())
            asked = answer(button)
            panel.import_button.click()
            events()
            self.assertEqual(len(asked), 1, (button, asked))
            self.assertIn(f"holds {held} measured pose(s)", asked[0])
            self.assertEqual(poses(), expected, (button, panel.status_label.text()))
        self.assertIn("3 poses added", panel.status_label.text())
        # Adding pose numbers the session has already is refused, nothing changed; the
        # question says so before, with the way out.
        asked = answer("Add")
        panel.import_button.click()
        events()
        self.assertIn(f"{panel.doc_session.Label} has 3 poses 10-12 of these already: Add "
                      f"would be refused. Replace them, or plan and run poses numbered after "
                      f"12.", asked[0])
        self.assertIn("already has the 3 poses 10-12 being added: number the new poses "
                      "after 12", panel.status_label.text())
        self.assertEqual(poses(), [10, 11, 12])
        # The refused step leaves no transaction open for the next one to join.
        self.assertIsNone(FreeCAD.getActiveTransaction())
        self.assertTrue(self.doc.UndoNames[0].startswith("Replace 3 recorded poses in "),
                        self.doc.UndoNames)

    # -- the panel's width; measurements replaced -------------------------------------
    def test_the_panel_fits_the_default_combo_view_width(self):
        from ThreePlanesWorkbench.gui.robot_controller import SIMULATOR_LABEL
        panel = self.open_panel()
        # the port list's own simulator entry (a typed URL is longer than any field)
        self.assertEqual(panel.port_combo.currentText(), SIMULATOR_LABEL)
        self.sims.add("threeplanes-gui")
        panel.connect_button.click()
        self.settle()
        self.assertIsNotNone(panel.controller, panel.status_label.text())
        # the widest readout: a negative displacement with three decimals
        panel.axis_combo.setCurrentIndex(2)
        panel.step_spin.setValue(38.765)
        panel.jog_minus.click()
        self.settle()
        self.assertEqual(panel.position_labels[2].text(), "-38.765")
        events(10)
        area = task_view(panel.form)
        self.assertEqual(cut_widgets(panel.form), [])
        self.assertEqual(area.horizontalScrollBar().maximum(), 0)
        # every button and readout lies within the visible width of the task view
        viewport = area.viewport()
        widgets = ([w for w in panel.form.findChildren(QtGui.QAbstractButton)
                    if w.isVisibleTo(panel.form)]
                   + panel.position_labels + [panel.state_label, panel.status_label,
                                              panel.progress])
        self.assertGreater(len(widgets), 20)
        for widget in widgets:
            left = widget.mapTo(viewport, QtCore.QPoint(0, 0)).x()
            self.assertGreaterEqual(left, 0, widget)
            self.assertLessEqual(left + widget.width(), viewport.width(),
                                 (type(widget).__name__, getattr(widget, "text", str)()))
        for spin in panel.form.findChildren(QtGui.QAbstractSpinBox):  # the value shows
            edit = spin.findChild(QtGui.QLineEdit)
            self.assertGreaterEqual(edit.width(), spin.fontMetrics().horizontalAdvance(
                spin.text()) + 4, spin.text())
        for label in panel.position_labels:  # the whole value shows
            self.assertGreaterEqual(label.contentsRect().width(),
                                    label.fontMetrics().horizontalAdvance(label.text()))
        path = save_panel(panel.form, "robot-panel-264.png")
        self.assertTrue(os.path.getsize(path) > 0)

    def test_replacing_measurements_says_which_result_is_now_stale(self):
        from ThreePlanesWorkbench.document import (calibrate_session, make_measurements,
                                                   make_session)
        from ThreePlanesWorkbench.engine.simulate.twin import make_twin
        twin = make_twin(seed=7)
        h = twin.calibration_motors(20)
        session = make_session.make_session(self.doc, twin.nominal, method="seed")
        make_measurements.import_measurements(session, twin.measure(h), (np.arange(len(h)), h))
        result = calibrate_session.calibrate_session(session)
        label = result.Label
        panel = self.open_panel()
        panel.journal_edit.setText(os.path.join(self.folder, "again.jsonl"))
        panel.poses_edit.setText(self.poses_file("three.csv", 3))
        self.connect("gui-stale")
        panel.run_button.click()
        self.settle()
        asked = answer("Replace")
        panel.import_button.click()
        events()
        self.assertEqual(len(asked), 1, asked)
        self.assertIn(f"holds {len(h)} measured pose(s) and 1 calibration result(s) computed from "
                      f"them ({label})", asked[0])
        text = panel.status_label.text()
        self.assertIn(f"3 poses replace the measurements of {session.Label}", text)
        self.assertIn(f"{label} was calibrated from the replaced measurements: "
                      f"calibrate again", text)
        self.assertIsNotNone(self.doc.getObject(result.Name))  # kept: the user decides
        # ... and marked in the tree and in its properties.
        self.assertEqual(result.Label, label + " (stale)")
        self.assertIn("replaced by 3 poses", result.StaleBecause)

    # -- the CMM-file mode: Pause while driving stops after that pose's points -------------
    def test_cmm_files_pose_by_pose_and_pause_while_driving(self):
        from ThreePlanesWorkbench.engine.simulate.twin import make_twin
        from ThreePlanesWorkbench.formats.csv_points import write_points_csv
        from ThreePlanesWorkbench.gui import preferences
        from ThreePlanesWorkbench.motion.simulator import ControllerSimulator, PtyServer
        sim = ControllerSimulator("grbl", time_factor=1)
        server = PtyServer(sim).start()
        self.addCleanup(server.stop)
        old_feed = preferences.get("Feed")
        preferences.put("Feed", 300.0)  # a move of a few mm takes about a second
        self.addCleanup(preferences.put, "Feed", old_feed)
        twin = make_twin(seed=0)
        panel = self.open_panel()
        panel.journal_edit.setText(os.path.join(self.folder, "cmm.jsonl"))
        panel.poses_edit.setText(self.poses_file("three.csv", 3))
        # a serial device (not tpsim://): no twin, the CMM's files are asked for
        panel.port_combo.setEditText(server.path)
        panel.connect_button.click()
        self.settle()
        self.assertIsNone(panel.twin)

        def give_points():
            """What the CMM measured at the pose reached, through the panel's file input."""
            self.assertTrue(panel.points_button.isEnabled())
            path = os.path.join(self.folder, f"pose{panel.waiting_pose}.csv")
            write_points_csv(path, twin.measure(panel.position[None]))
            panel.give_points(path)
            events()
        panel.run_button.click()
        self.settle()
        self.assertEqual(panel.waiting_pose, 0)
        self.assertIn("Pose 0 reached", panel.status_label.text())
        give_points()                       # pose 0 recorded; the move to pose 1 starts
        self.assertTrue(wait_until(sim.is_moving, timeout=10))
        self.assertTrue(panel.pause_button.isEnabled())
        panel.pause_button.click()
        # Pause says what it does, unlike STOP: the pose in progress is finished first
        self.assertEqual(panel.status_label.text(), "Pausing: the pose in progress is "
                         "finished (measured and recorded), then the session waits for "
                         "Resume.")
        save_panel(panel.form, "robot-session-pausing-264.png")
        self.settle()
        self.assertEqual(panel.waiting_pose, 1)  # the pose in progress is finished
        give_points()
        self.assertEqual(panel.status_label.text(), "Paused after pose 1.")
        self.assertEqual(sorted(panel.journal.recorded()), [0, 1])
        wait_until(lambda: False, timeout=0.3)
        self.assertFalse(sim.is_moving())   # not on to pose 2
        self.assertTrue(panel.resume_button.isEnabled())
        panel.resume_button.click()
        self.settle()
        self.assertEqual(panel.waiting_pose, 2)
        give_points()
        self.settle()
        self.assertIn("All 3 poses recorded", panel.status_label.text())
        self.assertEqual(journal_story(panel.journal.path),
                         ["pose0", "pose1", "resume", "pose2"])
