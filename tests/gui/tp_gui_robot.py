"""Drive-robot panel on the controller simulator (tpsim:// URL): connect, jog, refuse, home,
stop, and a measurement session that pauses on a dropped link and resumes."""
import os
import unittest

import FreeCADGui as Gui
import numpy as np

from PySide import QtCore, QtGui

from tpgui_helpers import DriveRobotPanelCase, answer, cut_widgets, events, save_panel, wait_until

PLAN_KEYS = ("PlanTranslation", "PlanRotation", "PlanMaxCondition", "PlanCriterion")


def type_into(spin, text):
    """Replace a spin box's text by typing ``text`` on the keyboard, then Enter."""
    spin.setFocus()
    spin.selectAll()
    keys = [(QtCore.Qt.Key_Period if c == "." else getattr(QtCore.Qt, f"Key_{c}"), c)
            for c in text] + [(QtCore.Qt.Key_Return, "\r")]
    for key, char in keys:
        for kind in (QtCore.QEvent.KeyPress, QtCore.QEvent.KeyRelease):
            QtGui.QApplication.sendEvent(spin, QtGui.QKeyEvent(kind, key, QtCore.Qt.NoModifier,
                                                               char))
    events()


class TestDriveRobotPanel(DriveRobotPanelCase, unittest.TestCase):
    folder_prefix = "tp-gui-robot-"
    document_name = "TpRobot"
    open_at_setup = True

    def setUp(self):
        # The planner's fields start from stored preferences: start every test from the
        # defaults, and leave them so (another run shares the settings).
        from ThreePlanesWorkbench.gui import preferences
        for key in PLAN_KEYS:
            preferences.put(key, preferences.DEFAULTS[key])
        self.addCleanup(lambda: [preferences.put(k, preferences.DEFAULTS[k]) for k in PLAN_KEYS])
        super().setUp()

    def connect(self, url):
        self.panel.port_combo.setEditText(url)
        self.panel.connect_button.click()
        self.settle()
        self.assertIsNotNone(self.panel.controller, self.panel.status_label.text())

    def shown_position(self):
        return [float(label.text()) for label in self.panel.position_labels]

    def test_connect_jog_refuse_and_home(self):
        from ThreePlanesWorkbench.motion import simulator
        self.assertEqual(self.panel.port_combo.itemText(0), "Simulator (digital twin)")
        self.assertTrue(self.panel.stop_button.isEnabled())
        self.assertFalse(self.panel.jog_plus.isEnabled())  # not connected
        self.connect("tpsim://gui-jog?time_factor=0.02")
        # the controller's own state (grbl status report), then where it connected
        self.assertTrue(self.panel.state_label.text().startswith("Idle (connected to "
                                                                 "tpsim://gui-jog"),
                        self.panel.state_label.text())
        self.assertEqual(self.shown_position(), [0.0] * 6)
        self.panel.axis_combo.setCurrentIndex(1)
        self.panel.step_spin.setValue(1.5)
        self.panel.jog_plus.click()
        self.settle()
        self.assertEqual(self.shown_position(), [0.0, 1.5, 0.0, 0.0, 0.0, 0.0])
        np.testing.assert_allclose(simulator.named("gui-jog").position(), [0, 1.5, 0, 0, 0, 0],
                                   atol=1e-3)
        # 1.5 + 39 mm is beyond the +-40 mm stroke: refused before anything is sent.
        moves = simulator.named("gui-jog").moves
        self.panel.step_spin.setValue(39.0)
        self.panel.jog_plus.click()
        self.settle()
        self.assertIn("outside the stroke", self.panel.status_label.text())
        self.assertEqual(simulator.named("gui-jog").moves, moves)
        self.assertEqual(self.shown_position()[1], 1.5)
        save_panel(self.panel.form, "robot-panel-connected.png")
        self.panel.home_button.click()
        self.settle()
        self.assertEqual(self.shown_position(), [0.0] * 6)
        self.assertEqual(self.panel.state_label.text(), "Idle (homed)")
        simulator.forget("gui-jog")

    def test_a_controller_in_alarm_connects_and_home_clears_it(self):
        """A controller that requires homing starts in Alarm: the panel connects to it (the
        command line refuses to move it), Home runs its cycle and the alarm is gone."""
        from ThreePlanesWorkbench.motion import simulator
        sim = simulator.named("gui-alarm", time_factor=0.02)
        sim.receive(b"G1 X99 F100\n")  # beyond its soft limits: ALARM:2
        self.assertEqual(sim.state, "Alarm")
        self.connect("tpsim://gui-alarm?time_factor=0.02")
        self.assertTrue(self.panel.state_label.text().startswith("Alarm (connected to "),
                        self.panel.state_label.text())
        self.panel.home_button.click()
        self.settle()
        self.assertEqual(self.panel.state_label.text(), "Idle (homed)")
        self.assertEqual(sim.state, "Idle")
        simulator.forget("gui-alarm")

    def test_the_pi_gcs_dialect_behind_the_same_panel(self):
        from ThreePlanesWorkbench.motion import simulator
        self.panel.dialect_combo.setCurrentText("gcs")
        self.connect("tpsim://gui-gcs?dialect=gcs&time_factor=0.02")
        self.panel.axis_combo.setCurrentIndex(5)
        self.panel.step_spin.setValue(2.25)
        self.panel.jog_minus.click()
        self.settle()
        self.assertEqual(self.shown_position(), [0, 0, 0, 0, 0, -2.25])
        self.assertTrue(any(line.startswith("MOV") for line in
                            simulator.named("gui-gcs").received if isinstance(line, str)))
        simulator.forget("gui-gcs")

    def test_connect_replaces_what_the_status_line_said_before(self):
        from ThreePlanesWorkbench.motion import simulator
        self.panel.stop_button.click()
        self.assertEqual(self.panel.status_label.text(), "Not connected: nothing to stop.")
        self.connect("tpsim://gui-status?time_factor=0.02")
        self.assertEqual(self.panel.status_label.text(),
                         "Connected to the grbl controller; its state and position are "
                         "shown below.")
        self.assertEqual([w for w in cut_widgets(self.panel.form)
                          if w.startswith("QLabel status")], [])
        save_panel(self.panel.form, "robot-panel-connected-264.png")
        simulator.forget("gui-status")

    def test_stop_halts_a_move_in_progress(self):
        from ThreePlanesWorkbench.gui import preferences
        from ThreePlanesWorkbench.motion import simulator
        self.connect("tpsim://gui-stop?time_factor=1")
        old_feed = preferences.get("Feed")
        preferences.put("Feed", 300.0)  # 20 mm at 300 mm/min: 4 s of motion
        try:
            self.panel.step_spin.setValue(20.0)
            self.panel.jog_plus.click()
            sim = simulator.named("gui-stop")
            self.assertTrue(wait_until(sim.is_moving, timeout=10))
            # The readouts follow the move (the controller's read-back, every 0.1 s).
            self.assertTrue(wait_until(lambda: 0.5 < self.shown_position()[0] < 15.0,
                                       timeout=10), self.shown_position())
            self.assertTrue(sim.is_moving())
            self.panel.stop_button.click()
            self.settle(timeout=20)
        finally:
            preferences.put("Feed", old_feed)
        self.assertFalse(sim.is_moving())
        stopped_at = sim.position()[0]
        self.assertLess(stopped_at, 19.0)  # it stopped well before the target
        self.assertEqual(self.panel.status_label.text(),
                         "Stopped by STOP during the jog: motion halted, position read back.")
        self.panel.state_button.click()  # what the controller says now
        self.settle()
        self.assertIn(self.panel.state_label.text(), ("Idle", "Hold:0", "Hold"))
        self.assertAlmostEqual(self.shown_position()[0], stopped_at, places=2)
        simulator.forget("gui-stop")

    def test_plan_poses_within_the_limits_of_the_fields(self):
        from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
        from ThreePlanesWorkbench.engine.plan import planning, workspace
        from ThreePlanesWorkbench.engine.robot.kinematics import (inverse_kinematics,
                                                                  jacobian_condition)
        from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
        from ThreePlanesWorkbench.formats.tables import read_poses
        from ThreePlanesWorkbench.gui import preferences
        panel = self.panel
        # The fields start from the planner's defaults (preferences untouched).
        self.assertEqual(panel.plan_count_spin.value(), 21)
        self.assertEqual(panel.translation_spin.value(), workspace.DEFAULT_TRANSLATION)
        self.assertEqual(panel.rotation_spin.value(), workspace.DEFAULT_ROTATION)
        self.assertEqual(panel.condition_spin.value(), workspace.DEFAULT_MAX_CONDITION)
        self.assertEqual(panel.criterion_combo.currentData(), planning.DEFAULT_CRITERION)
        self.assertEqual(panel.translation_spin.suffix(), " mm")
        self.assertEqual(panel.rotation_spin.suffix(), " deg")
        panel.journal_edit.setText(os.path.join(self.folder, "journal.jsonl"))
        panel.plan_count_spin.setValue(10)
        # Limits other than the defaults, typed into the fields. Condition 1.9 binds: on
        # the default robot home has 1.57 and the +-10 mm/+-5 deg box reaches 2.5 (its
        # 90th percentile is 1.95), so a planner ignoring it would put poses above 1.9.
        for spin, text in ((panel.translation_spin, "10"), (panel.rotation_spin, "2.5"),
                           (panel.condition_spin, "1.9")):
            type_into(spin, text)
        self.assertEqual((panel.translation_spin.value(), panel.rotation_spin.value(),
                          panel.condition_spin.value()), (10.0, 2.5, 1.9))
        panel.criterion_combo.setCurrentIndex(panel.criterion_combo.findData("D"))
        panel.plan_button.click()
        self.assertFalse(panel.plan_button.isEnabled())  # planning on the worker
        self.settle(timeout=120)
        path = os.path.join(self.folder, "journal-poses.csv")
        self.assertEqual(panel.poses_edit.text(), path, panel.status_label.text())
        numbers, poses = read_poses(path)
        self.assertEqual(list(numbers), list(range(10)))
        np.testing.assert_array_equal(poses[0], np.zeros(6))  # home first
        # 1e-9: the CSV's decimal rounding of values placed exactly on a limit
        self.assertLessEqual(np.abs(poses[:, :3]).max(), 10.0 + 1e-9)
        self.assertLessEqual(np.abs(poses[:, 3:]).max(), 2.5 + 1e-9)
        # D-optimal designs sit on the boundary: the limits are used, not just obeyed
        self.assertGreater(np.abs(poses[:, :3]).max(), 8.0)
        T = pose_to_matrix(poses)
        h = inverse_kinematics(default_nominal(), T)
        self.assertLessEqual(np.abs(h).max(), 40.0)
        self.assertLessEqual(jacobian_condition(default_nominal(), T, h).max(), 1.9 + 1e-6)
        self.assertEqual(len(np.unique(poses, axis=0)), 10)
        text = panel.status_label.text()
        self.assertIn("10 poses planned (D-optimal) within \u00b110 mm, \u00b12.5 deg, "
                      "condition \u2264 1.9", text)
        self.assertRegex(text, r"predicted post-calibration pose error \d+\.\d\d um, "
                               r"\d+\.\d{3}'")
        self.assertTrue(panel.plan_button.isEnabled())
        save_panel(panel.form, "robot-panel-planned.png")
        # What was planned with is remembered: the next panel starts from it.
        self.assertEqual([preferences.get(k) for k in PLAN_KEYS], [10.0, 2.5, 1.9, 1])
        self.panel.reject()
        events()
        from ThreePlanesWorkbench.gui.panel_robot import DriveRobotPanel
        self.panel = panel = DriveRobotPanel(self.doc)
        Gui.Control.showDialog(panel)
        events()
        self.assertEqual((panel.translation_spin.value(), panel.rotation_spin.value(),
                          panel.condition_spin.value(), panel.criterion_combo.currentData()),
                         (10.0, 2.5, 1.9, "D"))

    def test_too_few_planned_poses_are_told_with_the_number_needed(self):
        # 8 poses (home + 7) determine 9 + 7 x 6 = 51 of the full method's 57 unknowns
        # (tests/engine/test_identifiability.py): one more pose at least.
        panel = self.panel
        panel.journal_edit.setText(os.path.join(self.folder, "few.jsonl"))
        panel.plan_count_spin.setValue(8)
        panel.plan_button.click()
        self.settle(timeout=120)
        text = panel.status_label.text()
        self.assertIn("8 poses determine 51 of the 57 unknowns; the calibration needs at "
                      "least 9 poses", text)

    def test_plan_poses_refusals_go_to_the_status_line(self):
        from ThreePlanesWorkbench.gui import preferences
        from ThreePlanesWorkbench.gui.styles import ERROR_STYLE
        panel = self.panel
        panel.journal_edit.setText(os.path.join(self.folder, "journal.jsonl"))
        panel.plan_count_spin.setValue(5)
        path = os.path.join(self.folder, "journal-poses.csv")
        # Both limits 0: WorkspaceLimits refuses it before the worker starts.
        panel.translation_spin.setValue(0.0)
        panel.rotation_spin.setValue(0.0)
        panel.plan_button.click()
        events()
        self.assertIn("Not planned: translation and rotation limits are both 0",
                      panel.status_label.text())
        self.assertTrue(panel.plan_button.isEnabled())
        # Condition 1 (isotropic) is below home's 1.57: no pose qualifies; the planner's
        # refusal comes back from the worker to the status line.
        panel.translation_spin.setValue(5.0)
        panel.rotation_spin.setValue(2.0)
        panel.condition_spin.setValue(1.0)
        panel.plan_button.click()
        self.settle(timeout=120)
        text = panel.status_label.text()
        self.assertIn("plan poses: only 0 of ", text)
        self.assertIn("within +-5 mm, +-2 deg are reachable within the strokes and the "
                      "singularity margin (condition <= 1)", text)
        self.assertEqual(panel.status_label.styleSheet(), ERROR_STYLE)
        save_panel(panel.form, "robot-panel-plan-refused.png")
        self.assertFalse(os.path.exists(path))
        self.assertEqual(panel.poses_edit.text(), "")
        # A refused plan is not remembered.
        self.assertEqual([preferences.get(k) for k in PLAN_KEYS],
                         [preferences.DEFAULTS[k] for k in PLAN_KEYS])
        # no journal path: nothing to write next to
        panel.condition_spin.setValue(10.0)
        panel.journal_edit.setText("")
        panel.plan_button.click()
        events()
        self.assertIn("Not planned: no journal path", panel.status_label.text())

    def test_session_pauses_on_a_dropped_link_resumes_and_lands_in_the_document(self):
        from ThreePlanesWorkbench.engine.simulate.twin import make_twin
        from ThreePlanesWorkbench.formats.tables import write_poses
        from ThreePlanesWorkbench.motion import simulator
        poses = np.vstack([np.zeros(6), make_twin(seed=0).random_poses(
            5, translation=5.0, rotation=2.0, rng=np.random.default_rng(2))])
        path = os.path.join(self.folder, "poses.csv")
        write_poses(path, np.arange(len(poses)), poses)
        self.panel.journal_edit.setText(os.path.join(self.folder, "journal.jsonl"))
        self.panel.poses_edit.setText(path)
        # The 3rd move drops the link half-way (like a pulled USB cable).
        self.connect("tpsim://gui-session?time_factor=0.02&faults=drop@3")
        self.panel.run_button.click()
        self.settle()
        text = self.panel.status_label.text()
        self.assertIn("Paused at pose 2", text)
        self.assertEqual(sorted(self.panel.journal.recorded()), [0, 1])
        self.assertTrue(self.panel.resume_button.isEnabled())
        save_panel(self.panel.form, "robot-panel-paused.png")
        # The link dropped mid-move: the controller stopped part-way, neither at the start
        # nor at the target of that move, so Resume asks before it trusts the position.
        asked = answer("The robot is there")
        self.panel.resume_button.click()
        self.settle()
        self.assertEqual(len(asked), 1, asked)
        self.assertIn("position is unknown since the fault at pose 2", asked[0])
        self.settle()
        self.assertIn("All 6 poses recorded", self.panel.status_label.text())
        self.assertEqual(sorted(self.panel.journal.recorded()), list(range(6)))
        self.assertEqual(self.panel.progress.value(), 1000)
        faults = self.panel.journal.faults()
        self.assertEqual(len(faults), 1)
        self.assertTrue(self.panel.import_button.isEnabled())
        self.panel.import_button.click()
        events()
        self.assertEqual(len(self.panel.imported), 6)
        session = self.panel.doc_session
        self.assertEqual(session.Proxy.Type, "ThreePlanes::Session")
        h = {m.Pose: list(m.MotorDisplacements) for m in session.Group}
        recorded = self.panel.journal.recorded()
        for pose, record in recorded.items():
            np.testing.assert_allclose(h[pose], record["h_read"], atol=1e-9)
        from ThreePlanesWorkbench.gui.commands import COMMANDS
        self.panel.reject()
        events()
        self.assertTrue(COMMANDS["ThreePlanes_Calibrate"].IsActive())
        simulator.forget("gui-session")
