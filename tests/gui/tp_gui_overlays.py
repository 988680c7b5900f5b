"""Session overlays with many poses: 1000 simulated poses draw in a bounded number of Coin
nodes, the pose numbers only when few frames are drawn, and the "Poses shown" view
properties (range, every Nth, only the selected) choose the frames drawn."""
import unittest

import FreeCAD
import FreeCADGui as Gui
import numpy as np
from pivy import coin

from tpgui_helpers import events, save_view

POSES = 1000


def count_nodes(node):
    """Coin nodes in the graph under ``node`` (itself included)."""
    total = 1
    if node.isOfType(coin.SoGroup.getClassTypeId()):
        for i in range(node.getNumChildren()):
            total += count_nodes(node.getChild(i))
    return total


def legend_nodes(vp):
    """Nodes of the session's legend: a fixed few (a camera, a depth test switched off, its
    background's 5 and 4 per line of text), whatever the number of poses."""
    nodes = count_nodes(vp._legend.node)
    assert nodes == 9 + 4 * len(vp._legend.lines), nodes
    return nodes


def drawn_lines(triads):
    """What Coin is given to draw: per frame (origin, X end, Y end, Z end), shape (N, 4, 3).

    Read back from the nodes (the coordinates and each axis colour's line indices), not
    from the TriadSet's own arrays."""
    coords = np.array([tuple(v) for v in triads._coords.point.getValues()]).reshape(-1, 3)
    out = np.zeros((len(coords) // 4, 4, 3))
    for axis, lines in enumerate(triads._lines):
        index = np.array(lines.coordIndex.getValues()).reshape(-1, 3)
        np.testing.assert_array_equal(index[:, 2], -1)
        out[:, 0] = coords[index[:, 0]]
        out[:, 1 + axis] = coords[index[:, 1]]
    return out


def labels(triads):
    """The strings of the SoText2 nodes under a TriadSet."""
    search = coin.SoSearchAction()
    search.setType(coin.SoText2.getClassTypeId())
    search.setInterest(coin.SoSearchAction.ALL)
    search.apply(triads.node)
    paths = search.getPaths()
    return [paths[i].getTail().string.getValues()[0] for i in range(paths.getLength())]


class TestManyPoseOverlays(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        from ThreePlanesWorkbench.document import make_measurements, make_session
        from ThreePlanesWorkbench.engine.simulate.twin import make_twin
        cls.twin = make_twin(seed=4)
        rng = np.random.default_rng(8)
        h = cls.twin.calibration_motors(POSES - 1, rng=rng)
        Gui.activateWorkbench("ThreePlanesWorkbench")
        cls.doc = FreeCAD.newDocument("TpOverlays")
        cls.session = make_session.make_session(cls.doc, cls.twin.nominal, nominal_source="twin")
        cls.created = make_measurements.import_measurements(
            cls.session, cls.twin.measure(h, rng=rng), dict(enumerate(h)))
        for measurement in cls.created:  # as the import panels leave them
            measurement.ViewObject.Visibility = False
        events()
        # (before any test shows a pose)
        cls.pose_nodes = sum(count_nodes(m.ViewObject.Proxy.root) for m in cls.created)

    @classmethod
    def tearDownClass(cls):
        FreeCAD.closeDocument(cls.doc.Name)
        events()

    def setUp(self):
        from ThreePlanesWorkbench.gui import overlays, preferences
        vobj = self.session.ViewObject
        defaults = {"FirstPose": 0, "LastPose": -1, "EveryNth": 1, "OnlySelected": False,
                    "MaxLabels": overlays.MAX_LABELS,
                    "Exaggeration": preferences.get("Exaggeration")}
        for name, value in defaults.items():
            setattr(vobj, name, value)
        events()
        self.vp = self.session.ViewObject.Proxy

    def tearDown(self):
        Gui.Selection.clearSelection()
        events()

    def test_a_thousand_poses_in_a_bounded_number_of_nodes(self):
        vp, vobj = self.vp, self.session.ViewObject
        self.assertEqual(len(vp.triads), POSES)
        self.assertEqual(len(vp.nominal_triads), POSES)
        # Two TriadSets of 11 nodes and 13 of (empty) labels, and the root; no labels for
        # 1000 frames. One Triad per pose (the earlier drawing) made about 40 nodes per
        # pose: 40,000 here.
        self.assertFalse(vp.triads.labelled)
        self.assertLessEqual(count_nodes(vp.root) - legend_nodes(vp), 49)
        self.assertEqual(labels(vp.triads), [])
        # The poses' own overlays are hidden: nothing is built for them (their root only).
        self.assertEqual(self.pose_nodes, POSES)
        Gui.SendMsgToActiveView("ViewFit")
        save_view("overlays-1000-poses.png")
        # What Coin draws is the measured frames: with no exaggeration and no Planes object
        # (base frame = document frame) each drawn frame is the pose's RelativePose.
        vobj.Exaggeration = 1.0
        events()
        lines = drawn_lines(vp.triads)
        self.assertEqual(lines.shape, (POSES, 4, 3))
        size = vobj.TriadSize
        for k in (0, 1, 517, POSES - 1):
            m = self.created[k]
            self.assertEqual(m.Pose, k)
            placement = m.RelativePose
            origin = np.array(tuple(placement.Base))
            R = np.array(placement.Rotation.toMatrix().A).reshape(4, 4)[:3, :3]
            # 1e-4 mm: Coin keeps single-precision floats of coordinates ~100 mm
            np.testing.assert_allclose(lines[k, 0], origin, atol=1e-4)
            np.testing.assert_allclose(lines[k, 1:], origin + size * R.T, atol=1e-4)

    def test_pose_range_every_nth_and_labels(self):
        vp, vobj = self.vp, self.session.ViewObject
        vobj.FirstPose = 100
        vobj.LastPose = 199
        vobj.EveryNth = 10
        events()
        self.assertEqual(len(vp.triads), 10)
        self.assertEqual(len(vp.nominal_triads), 10)
        # 10 frames: labelled with their pose numbers, in order
        self.assertTrue(vp.triads.labelled)
        self.assertEqual(labels(vp.triads), [str(p) for p in range(100, 200, 10)])
        self.assertEqual(labels(vp.nominal_triads), [])
        # root + 2 x (11 nodes + 13 of labels) + the labels' colour + 3 per label, and the
        # legend
        self.assertEqual(count_nodes(vp.root) - legend_nodes(vp), 1 + 48 + 1 + 3 * 10)
        # the frames drawn are those of the poses kept, by pose number
        by_pose = {pose: drawn for pose, _, drawn in vp.frames()}
        np.testing.assert_allclose(vp.triads.transforms,
                                   [by_pose[p] for p in range(100, 200, 10)])
        Gui.SendMsgToActiveView("ViewFit")
        save_view("overlays-range-every-10th.png")
        # beyond MaxLabels frames, no labels
        vobj.EveryNth = 1
        vobj.MaxLabels = 99
        events()
        self.assertEqual(len(vp.triads), 100)
        self.assertFalse(vp.triads.labelled)
        vobj.MaxLabels = 100
        events()
        self.assertEqual(len(labels(vp.triads)), 100)
        # LastPose -1: up to the last pose
        vobj.LastPose = -1
        vobj.EveryNth = 100
        events()
        self.assertEqual(labels(vp.triads), [str(p) for p in range(100, POSES, 100)])

    def test_only_the_selected_poses(self):
        vp, vobj = self.vp, self.session.ViewObject
        vobj.OnlySelected = True
        events()
        self.assertEqual(len(vp.triads), 0)  # nothing selected
        pose_7 = self.created[7]
        Gui.Selection.addSelection(pose_7)
        events()
        self.assertEqual(labels(vp.triads), ["7"])
        Gui.Selection.addSelection(self.created[400])
        events()
        self.assertEqual(labels(vp.triads), ["7", "400"])
        Gui.SendMsgToActiveView("ViewFit")
        save_view("overlays-selected-poses.png")
        Gui.Selection.removeSelection(pose_7)
        events()
        self.assertEqual(labels(vp.triads), ["400"])
        Gui.Selection.clearSelection()
        events()
        self.assertEqual(len(vp.triads), 0)
        vobj.OnlySelected = False
        events()
        self.assertEqual(len(vp.triads), POSES)

    def test_a_pose_overlay_is_built_when_shown(self):
        m = self.created[3]
        self.addCleanup(setattr, m.ViewObject, "Visibility", False)
        root = m.ViewObject.Proxy.root
        self.assertEqual(root.getNumChildren(), 0)
        m.ViewObject.Visibility = True
        events()
        # three planes' markers and the triad
        self.assertEqual(root.getNumChildren(), 4)
        self.assertEqual(sum(len(mk.points) for mk in m.ViewObject.Proxy.markers.values()),
                         3 * self.twin.points_per_plane)


if __name__ == "__main__":
    unittest.main()
