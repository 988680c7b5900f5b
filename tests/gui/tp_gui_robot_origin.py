"""Drive-robot panel on a simulated controller that homes (tpsim:// URL, ``homing=1``,
grbl ``$22=1``): without an origin a session is refused before anything moves or is
written, in the panel's words (its Origin field, not the command line's ``--origin``);
with one, every move is made from it, the journal keeps it, and the panel fits the task
dock's default width."""
import os
import unittest

import numpy as np

from tpgui_helpers import DriveRobotPanelCase, cut_widgets, save_panel

SIM = "gui-origin"
ORIGIN = np.array([2.0, -3.0, 1.5, 0.0, 4.0, -2.5])  # machine position of h = 0, mm


class TestRobotPanelOrigin(DriveRobotPanelCase, unittest.TestCase):
    folder_prefix = "tp-gui-robot-origin-"
    document_name = "TpRobotOrigin"
    open_at_setup = True
    simulators = (SIM,)

    def connect(self):
        self.panel.port_combo.setEditText(f"tpsim://{SIM}?time_factor=0.02&homing=1")
        self.panel.connect_button.click()
        self.settle()
        self.assertIsNotNone(self.panel.controller, self.panel.status_label.text())

    def test_a_homing_controller_needs_the_origin_field_and_moves_from_it(self):
        from ThreePlanesWorkbench.engine.simulate.twin import make_twin
        from ThreePlanesWorkbench.formats.tables import write_poses
        from ThreePlanesWorkbench.motion import simulator
        from ThreePlanesWorkbench.motion.journal import Journal
        panel = self.panel
        twin = make_twin(seed=0)
        poses = np.vstack([np.zeros(6), twin.random_poses(
            2, translation=5.0, rotation=2.0, rng=np.random.default_rng(4))])
        plan = os.path.join(self.folder, "plan.csv")
        write_poses(plan, range(3), poses)
        panel.poses_edit.setText(plan)
        journal = os.path.join(self.folder, "session.jsonl")
        panel.journal_edit.setText(journal)
        # The Origin row fits the default width, its longest value too (a field scrolls).
        panel.origin_edit.setText(",".join(f"{v:.3f}" for v in ORIGIN - 100.0))
        self.assertEqual(cut_widgets(panel.form), [])
        panel.origin_edit.clear()
        # No origin: refused before a move or a journal, naming the panel's field.
        self.connect()
        panel.run_button.click()
        self.settle()
        status = panel.status_label.text()
        self.assertIn("Origin field", status)
        self.assertIn("$22=1", status)
        self.assertNotIn("--origin", status)
        self.assertEqual(simulator.named(SIM).moves, 0)
        self.assertFalse(os.path.exists(journal))
        save_panel(panel.form, "robot_origin_refused.png")
        # A bad origin is refused at Connect, naming the field.
        panel.disconnect_button.click()
        self.settle()
        self.assertTrue(panel.origin_edit.isEnabled())
        panel.origin_edit.setText("1,2,3")
        panel.connect_button.click()
        self.settle()
        self.assertIn("Origin '1,2,3' is not six numbers", panel.status_label.text())
        # The origin given: the session runs, every move made from it, the journal keeps it.
        panel.origin_edit.setText(",".join(f"{v:g}" for v in ORIGIN))
        self.connect()
        self.assertFalse(panel.origin_edit.isEnabled())  # read at Connect
        panel.run_button.click()
        self.settle()
        self.assertIn("All 3 poses recorded", panel.status_label.text())
        recorded = Journal.open(journal)
        self.assertEqual(recorded.header["options"]["origin"], ORIGIN.tolist())
        last = np.asarray(recorded.recorded()[2]["h_commanded"])
        # the simulator's machine position is the origin plus the last pose's h, within
        # half the last decimal of the G1 words (four decimals)
        np.testing.assert_allclose(simulator.named(SIM).position(), ORIGIN + last,
                                   atol=0.5e-4 + 1e-9)
        save_panel(panel.form, "robot_origin.png")



if __name__ == "__main__":
    unittest.main()
