"""Drive-robot panel with a live CMM over I++ DME: the CMM box (host, port, tool, clearance,
touch points, homing) and its state line; an unhomed CMM refused before anything moves,
then homed when the box allows it; a "Surface not found" pauses the session, Resume asks
before ClearAllErrors and measures every pose exactly once. The CMM is the project's I++
simulator over the digital twin's corner at the TRUE pose of the simulated robot."""
import functools
import os
import unittest

import FreeCADGui as Gui
import numpy as np

from tp_gui_robot_session import answer, journal_story
from tpgui_helpers import DriveRobotPanelCase, cut_widgets, events, save_panel

PER_POSE = 12    # the twin's 4 points on each of the 3 planes
RADIUS = 1.5


class TestRobotPanelLiveCmm(DriveRobotPanelCase, unittest.TestCase):
    folder_prefix = "tp-gui-robot-cmm-"
    document_name = "TpRobotCmm"
    simulators = ("tp-gui-ipp",)
    settle_seconds = 120

    def test_a_live_cmm_refused_unhomed_then_homed_paused_cleared_and_every_pose_once(self):
        from ThreePlanesWorkbench.engine.simulate.twin import make_twin
        from ThreePlanesWorkbench.formats.csv_points import write_points_csv
        from ThreePlanesWorkbench.formats.tables import write_poses
        from ThreePlanesWorkbench.gui.panel_robot import DriveRobotPanel
        from ThreePlanesWorkbench.motion import simulator
        from ThreePlanesWorkbench.motion.ipp_simulator import CornerPart, IppServer, SimulatedCmm
        from ThreePlanesWorkbench.motion.journal import Journal
        twin = make_twin(seed=0, noise_um=0.0)
        sim = simulator.named("tp-gui-ipp", time_factor=0.01)

        @functools.lru_cache(maxsize=8)
        def true_frame(h):
            return twin.mTb @ twin.true_pose(np.array(h))
        part = CornerPart(lambda: true_frame(tuple(sim.position())), twin.plane_normals)
        cmm = SimulatedCmm(part, homed=False, noise_mm=0.001,
                           tools={"Probe1": RADIUS, "Star2": 2.5},
                           home_position=twin.mTb[:3, 3] + [0.0, 0.0, 120.0],
                           faults={PER_POSE + 5: "1006"})
        server = IppServer(cmm).__enter__()
        self.addCleanup(server.__exit__, None, None, None)
        touch = os.path.join(self.folder, "home-touch.csv")
        write_points_csv(touch, twin.measure(np.zeros((1, 6))))
        poses = os.path.join(self.folder, "three.csv")
        write_poses(poses, np.arange(3), np.vstack([np.zeros(6), twin.random_poses(
            2, translation=5.0, rotation=2.0, rng=np.random.default_rng(4))]))

        self.panel = panel = DriveRobotPanel(self.doc)
        Gui.Control.showDialog(panel)
        events()
        panel.port_combo.setEditText("tpsim://tp-gui-ipp")
        panel.connect_button.click()
        self.settle()
        box = panel.cmm
        self.assertFalse(box.host_edit.isVisible())     # the files source: no I++ fields
        box.source_combo.setCurrentIndex(box.source_combo.findData("ipp"))
        events()
        self.assertTrue(box.host_edit.isVisible())
        box.host_edit.setText("127.0.0.1")
        box.port_spin.setValue(server.port)
        box.tool_edit.setText("Probe1")
        box.clearance_spin.setValue(12.0)
        box.touch_edit.setText(touch)
        panel.poses_edit.setText(poses)
        journal = os.path.join(self.folder, "live.jsonl")
        panel.journal_edit.setText(journal)
        events(10)
        self.assertEqual(cut_widgets(panel.form), [])   # the I++ rows fit 264 px too

        # not homed and homing not allowed: refused before the robot or the CMM moves
        panel.run_button.click()
        self.settle()
        self.assertIn("not homed", panel.status_label.text())
        self.assertIn("not homed", box.state_label.text())
        self.assertEqual(cmm.moves, [])
        self.assertEqual(Journal.open(journal).recorded(), {})
        self.assertTrue(panel.resume_button.isEnabled())
        self.assertTrue(box.home_check.isEnabled())     # the fields can be put right

        # allowed to home: Home(), then the poses; the 17th touch finds no surface
        box.home_check.setChecked(True)
        panel.resume_button.click()
        self.settle()
        self.assertTrue(cmm.homed)
        self.assertIn("Surface not found", panel.status_label.text())
        self.assertIn("pose 1, plane beta, point 1", panel.status_label.text())
        self.assertIn("holds an error: Surface not found (1006)", box.state_label.text())
        self.assertEqual(sorted(Journal.open(journal).recorded()), [0])
        save_panel(panel.form, "robot-panel-ipp-paused.png")

        # Resume asks before ClearAllErrors: cancelled, nothing is sent
        asked = answer("Cancel")
        panel.resume_button.click()
        self.settle()
        self.assertIn("Surface not found", asked[0])
        self.assertIn("still holds its error", panel.status_label.text())
        self.assertIsNotNone(cmm.error)
        # confirmed: cleared, pose 1 measured again from its first point, then pose 2
        asked = answer("Clear and resume")
        panel.resume_button.click()
        self.settle()
        self.assertEqual(len(asked), 1, asked)
        self.assertIn("All 3 poses recorded", panel.status_label.text())
        self.assertIn("homed, tool Probe1 (r 1.5 mm)", box.state_label.text())
        self.assertEqual(journal_story(journal)[-3:], ["resume", "pose1", "pose2"])
        self.assertEqual(cmm.pt_meas_count, 3 * PER_POSE + 5)
        self.assertEqual(cmm.collisions, [])
        recorded = Journal.open(journal).recorded()
        self.assertEqual(sorted(recorded), [0, 1, 2])
        for record in recorded.values():
            mTp = twin.mTb @ twin.true_pose(np.array(record["h_read"]))
            for j, plane in enumerate(record["planes"]):
                normal = mTp[:3, :3] @ twin.plane_normals[j]
                distance = (np.array(plane["xyz"]) - mTp[:3, 3]) @ normal
                self.assertLess(np.abs(distance).max(), 0.006)   # 1 um noise, h to 0.5 um
                self.assertEqual(plane["tool"], "Probe1")
        log = open(journal + ".log").read()
        self.assertIn("cmm > 00003 Home()", log)
        self.assertIn("ClearAllErrors()", log)
        save_panel(panel.form, "robot-panel-ipp-done.png")


if __name__ == "__main__":
    unittest.main()
