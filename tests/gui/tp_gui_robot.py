"""Drive-robot panel on the controller simulator (tpsim:// URL): connect, jog, refuse, home,
stop, and a measurement session that pauses on a dropped link and resumes."""
import os
import shutil
import tempfile
import unittest

import FreeCAD
import FreeCADGui as Gui
import numpy as np

from tpgui_helpers import events, save_panel, wait_until, widen_combo_view


class TestDriveRobotPanel(unittest.TestCase):
    def setUp(self):
        Gui.activateWorkbench("ThreePlanesWorkbench")
        widen_combo_view()
        self.folder = tempfile.mkdtemp(prefix="tp-gui-robot-")
        self.doc = FreeCAD.newDocument("TpRobot")
        from ThreePlanesWorkbench.gui.panel_robot import DriveRobotPanel
        self.panel = DriveRobotPanel(self.doc)
        Gui.Control.showDialog(self.panel)
        events()

    def tearDown(self):
        if Gui.Control.activeDialog():
            self.panel.reject()
        events()
        FreeCAD.closeDocument(self.doc.Name)
        shutil.rmtree(self.folder, ignore_errors=True)

    def settle(self, timeout=60):
        self.assertTrue(wait_until(lambda: not self.panel.is_busy(), timeout=timeout))
        events()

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
            self.panel.stop_button.click()
            self.settle(timeout=20)
        finally:
            preferences.put("Feed", old_feed)
        self.assertFalse(sim.is_moving())
        stopped_at = sim.position()[0]
        self.assertLess(stopped_at, 19.0)  # it stopped well before the target
        self.assertIn("Hold", self.panel.status_label.text())
        self.panel.state_button.click()  # what the controller says now
        self.settle()
        self.assertIn(self.panel.state_label.text(), ("Idle", "Hold:0", "Hold"))
        self.assertAlmostEqual(self.shown_position()[0], stopped_at, places=2)
        simulator.forget("gui-stop")

    def test_plan_poses_fills_the_poses_field(self):
        from ThreePlanesWorkbench.engine.kinematics import inverse_kinematics
        from ThreePlanesWorkbench.engine.nominal import default_nominal
        from ThreePlanesWorkbench.engine.rotations import pose_to_matrix
        from ThreePlanesWorkbench.formats.tables import read_poses
        self.assertEqual(self.panel.plan_count_spin.value(), 21)
        self.panel.journal_edit.setText(os.path.join(self.folder, "journal.jsonl"))
        self.panel.plan_count_spin.setValue(10)
        self.panel.plan_button.click()
        self.assertFalse(self.panel.plan_button.isEnabled())  # planning on the worker
        self.settle(timeout=120)
        path = os.path.join(self.folder, "journal-poses.csv")
        self.assertEqual(self.panel.poses_edit.text(), path, self.panel.status_label.text())
        self.assertTrue(os.path.isfile(path))
        numbers, poses = read_poses(path)
        self.assertEqual(list(numbers), list(range(10)))
        np.testing.assert_array_equal(poses[0], np.zeros(6))  # home first
        # within the planner's default limits: +-8 mm, +-4 deg, strokes +-40 mm
        # (1e-9: the CSV's decimal rounding of values placed exactly on a limit)
        self.assertLessEqual(np.abs(poses[:, :3]).max(), 8.0 + 1e-9)
        self.assertLessEqual(np.abs(poses[:, 3:]).max(), 4.0 + 1e-9)
        h = inverse_kinematics(default_nominal(), pose_to_matrix(poses))
        self.assertLessEqual(np.abs(h).max(), 40.0)
        self.assertEqual(len(np.unique(poses, axis=0)), 10)
        text = self.panel.status_label.text()
        self.assertIn("10 poses planned (I-optimal)", text)
        # 10 poses determine every parameter: a finite prediction (about 1 um, planning docs)
        self.assertRegex(text, r"predicted post-calibration pose error \d+\.\d\d um, "
                               r"\d+\.\d{3}'")
        self.assertTrue(self.panel.plan_button.isEnabled())
        save_panel(self.panel.form, "robot-panel-planned.png")
        # bad input goes to the status line, not into a traceback
        self.panel.journal_edit.setText("")
        self.panel.plan_button.click()
        events()
        self.assertIn("Not planned: no journal path", self.panel.status_label.text())

    def test_session_pauses_on_a_dropped_link_resumes_and_lands_in_the_document(self):
        from ThreePlanesWorkbench.engine.twin import make_twin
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
        self.panel.resume_button.click()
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
