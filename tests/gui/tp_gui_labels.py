"""Pose labels that do not collide: a 21-pose session's frames stand a few millimetres
apart, and their numbers, written at each origin, covered one another. The labels are
placed in screen pixels at each render (overlays.ScreenLabels): checked here against the
projection of the frames' origins, in three views and two window sizes, with screenshots."""
import itertools
import unittest

import FreeCAD
import FreeCADGui as Gui
import numpy as np

from tpgui_helpers import events, save_view
from tp_gui_workflow import corner_solid

POSES = 20  # and home: 21 frames, the paper's campaign


def overlapping(a, b):
    """Two boxes (x0, y0, x1, y1) share area."""
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


class TestPoseLabels(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        from ThreePlanesWorkbench.document import make_measurements, make_planes, make_session
        from ThreePlanesWorkbench.engine.simulate.twin import make_twin
        from ThreePlanesWorkbench.document.geometry import outward_plane, solid_face
        twin = make_twin(seed=3)
        h = twin.calibration_motors(POSES, rng=np.random.default_rng(5))
        Gui.activateWorkbench("ThreePlanesWorkbench")
        cls.doc = FreeCAD.newDocument("TpLabels")
        part = cls.doc.addObject("Part::Feature", "EndEffector")
        part.Shape = corner_solid(twin.plane_normals)
        cls.doc.recompute()
        faces = []
        for normal in twin.plane_normals:
            faces.append(next(
                (part, f"Face{i + 1}") for i in range(len(part.Shape.Faces))
                if np.allclose(outward_plane(*solid_face(part, f"Face{i + 1}"))[1], normal,
                               atol=1e-7)))
        cls.planes = make_planes.make_planes(cls.doc, *faces)
        cls.session = make_session.make_session(cls.doc, twin.nominal, planes=cls.planes,
                                                nominal_source="twin")
        for m in make_measurements.import_measurements(cls.session, twin.measure(h),
                                                       (np.arange(len(h)), h)):
            m.ViewObject.Visibility = False  # as the import panels leave them
        cls.session.ViewObject.Exaggeration = 50.0
        events()

    @classmethod
    def tearDownClass(cls):
        FreeCAD.closeDocument(cls.doc.Name)
        events()

    def check_layout(self, labels, viewport, others=()):
        """No two labels (nor ``others``' boxes) overlap, none covers another anchor, each
        is inside the viewport and near its anchor, with a leader line when moved."""
        boxes, anchors = labels.boxes, labels.screen_anchors
        self.assertEqual(len(boxes), len(labels.texts))
        self.assertTrue(labels.shown.all())  # every origin is in sight after View fit
        for (i, a), (j, b) in itertools.combinations(enumerate(boxes), 2):
            self.assertFalse(overlapping(a, b), (labels.texts[i], labels.texts[j], a, b))
        for a in boxes:
            for other in others:
                self.assertFalse(overlapping(a, other), (a, other))
        for i, box in enumerate(boxes):
            self.assertTrue(0 <= box[0] and box[2] <= viewport[0]
                            and 0 <= box[1] and box[3] <= viewport[1], box)
            for j, anchor in enumerate(anchors):
                if j != i:
                    self.assertFalse(box[0] < anchor[0] < box[2] and box[1] < anchor[1] < box[3],
                                     (labels.texts[i], labels.texts[j]))
            centre = 0.5 * (box[:2] + box[2:])
            self.assertLess(np.linalg.norm(centre - anchors[i]), 160.0, labels.texts[i])
        # a leader from each anchor whose label was moved off it, ending on its box
        moved = [i for i, box in enumerate(boxes)
                 if np.linalg.norm(np.clip(anchors[i], box[:2], box[2:]) - anchors[i]) > 4.0]
        leaders = labels.leaders
        self.assertEqual(len(leaders), len(moved))
        np.testing.assert_allclose(leaders[:, 0], anchors[moved], atol=0.01)

    def naive_overlaps(self, labels):
        """Pairs of labels that would overlap if written at their anchors (as before)."""
        boxes = np.hstack([labels.screen_anchors, labels.screen_anchors + labels.sizes])
        return sum(overlapping(a, b) for a, b in itertools.combinations(boxes, 2))

    def test_labels_are_placed_apart_in_every_view(self):
        from pivy import coin
        vp = self.session.ViewObject.Proxy
        labels = vp.triads.screen_labels
        planes_labels = self.planes.ViewObject.Proxy.triad.labels
        self.assertEqual(labels.texts, [str(p) for p in range(POSES + 1)])
        view = Gui.activeDocument().activeView()
        for name, look in (("isometric", view.viewIsometric), ("top", view.viewTop),
                           ("front", view.viewFront)):
            look()
            Gui.SendMsgToActiveView("ViewFit")
            for size in ((900, 700), (640, 480)):
                save_view(f"labels-{POSES + 1}-poses-{name}-{size[0]}.png", *size)
                # the layout of this render: its viewport, the anchors where the origins
                # project by the camera (independently of the render's state elements)
                self.assertEqual(tuple(labels.viewport), size)
                camera = view.getCameraNode()
                volume = camera.getViewVolume(size[0] / size[1])
                origins = vp.triads.transforms[:, :3, 3]
                expected = np.array([volume.projectToScreen(coin.SbVec3f(*p.tolist()))
                                     .getValue()[:2] for p in origins]) * size
                np.testing.assert_allclose(labels.screen_anchors, expected, atol=0.5)
                self.check_layout(labels, size, others=planes_labels.boxes)
                # off the axes drawn (both triad sets') where there is room
                from ThreePlanesWorkbench.gui.label_layout import line_samples
                segments = []
                for triads in (vp.triads, vp.nominal_triads):
                    ends = np.concatenate([triads.transforms[:, None, :3, 3],
                                           triads.axis_end_points()], axis=1)
                    for axis in (1, 2, 3):
                        segments += [[ends[k, 0], ends[k, axis]] for k in range(len(ends))]
                flat = np.array(segments).reshape(-1, 3)
                px = np.array([volume.projectToScreen(coin.SbVec3f(*p.tolist()))
                               .getValue()[:2] for p in flat]) * size
                samples = line_samples(px.reshape(-1, 2, 2), 2.0)
                texts = labels.texts + planes_labels.texts
                on_lines = [texts[i] for i, b in enumerate(np.vstack([labels.boxes,
                                                                      planes_labels.boxes]))
                            if np.any((samples[:, 0] > b[0]) & (samples[:, 0] < b[2])
                                      & (samples[:, 1] > b[1]) & (samples[:, 1] < b[3]))]
                # (room for all here; a label may have to sit on a line in a crowd)
                self.assertLessEqual(len(on_lines), 2, (name, size, on_lines))
                self.assertEqual(planes_labels.texts, ["nominal platform frame"])
                self.assertEqual(planes_labels.view_key, labels.view_key)
                if name == "isometric":  # the case is a real one: naive labels collide
                    self.assertGreater(self.naive_overlaps(labels), 3, name)

    def test_an_origin_out_of_sight_has_no_label(self):
        from pivy import coin
        view = Gui.activeDocument().activeView()
        view.viewIsometric()
        Gui.SendMsgToActiveView("ViewFit")
        labels = self.session.ViewObject.Proxy.triads.screen_labels
        # zoomed in on pose 0's origin: the frames far from it leave the picture
        camera = view.getCameraNode()
        origins = self.session.ViewObject.Proxy.triads.transforms[:, :3, 3]
        camera.focalDistance = camera.focalDistance.getValue()
        camera.height = 6.0
        centre = origins[0]
        direction = camera.orientation.getValue().multVec(coin.SbVec3f(0, 0, -1)).getValue()
        camera.position = tuple(centre - 200.0 * np.array(direction))
        save_view("labels-zoomed-in.png", 900, 700)
        inside = np.all((labels.screen_anchors >= 0) & (labels.screen_anchors <= (900, 700)),
                        axis=1)
        self.assertTrue(inside[0])
        self.assertFalse(inside.all())
        np.testing.assert_array_equal(labels.shown, inside)
        # those shown are laid out as before; the others are nowhere on the screen
        self.assertTrue(np.all(labels.boxes[~labels.shown, 2] < 0))
        self.assertEqual(len(labels.leaders), int(np.sum(
            [np.linalg.norm(np.clip(a, b[:2], b[2:]) - a) > 4.0
             for a, b in zip(labels.screen_anchors[inside], labels.boxes[inside])])))

    def test_every_pose_shown_keeps_labels_to_their_own_lines(self):
        # Each pose's own triad shown (a label each): labels beyond overlays.CROWD in a
        # document keep to their own lines, else each would project all the others'
        # (quadratic: 20 poses are few, but the rule is the same for 1000).
        from ThreePlanesWorkbench.gui import overlays
        poses = [o for o in self.session.Group if hasattr(o, "RelativePose")]
        self.addCleanup(lambda: [setattr(m.ViewObject, "Visibility", False) for m in poses])
        saved = overlays.CROWD
        self.addCleanup(setattr, overlays, "CROWD", saved)
        overlays.CROWD = 5  # 21 poses + the session's and the Planes' labels: a crowd
        for m in poses:
            m.ViewObject.Visibility = True
        events()
        view = Gui.activeDocument().activeView()
        view.viewIsometric()
        Gui.SendMsgToActiveView("ViewFit")
        save_view("labels-every-pose-shown.png")  # its cost: benchmarks/bench_overlays.py
        triad_labels = [m.ViewObject.Proxy.triad.labels for m in poses]
        self.assertEqual([t.texts for t in triad_labels],
                         [[f"pose {m.Pose}"] for m in poses])
        self.assertGreater(len(triad_labels[0].scene_members()), overlays.CROWD)
        avoid, lines = triad_labels[0].obstacles(triad_labels[0].view_key,
                                                 np.eye(4), (900, 700))
        self.assertEqual((len(avoid), len(lines)), (0, 3))  # its own three axes only

    def test_the_view_on_screen_lays_out_its_own_viewport(self):
        view = Gui.activeDocument().activeView()
        view.viewIsometric()
        Gui.SendMsgToActiveView("ViewFit")
        view.redraw()
        labels = self.session.ViewObject.Proxy.triads.screen_labels
        ok = False
        for _ in range(50):
            events()
            if labels.viewport is not None and tuple(labels.viewport) not in (
                    (900, 700), (640, 480), (1.0, 1.0)):
                ok = True
                break
        self.assertTrue(ok, labels.viewport)
        self.check_layout(labels, labels.viewport)


if __name__ == "__main__":
    unittest.main()
