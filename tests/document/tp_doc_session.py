"""Sessions and measurements: import of a campaign, fitted planes and frames, refusals."""
import unittest
import warnings

import numpy as np

from ThreePlanesWorkbench.document import make_measurements, make_planes, make_robot, make_session
from ThreePlanesWorkbench.engine.measure.rotations import invert_transform
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.core.diagnostics import NOTE, Diagnostics, ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints
from ThreePlanesWorkbench.usecases.simulated_campaign import write_simulated_campaign
from tp_docfixtures import new_document, placement_matrix, robot_with_planes, snapshot
from tp_robotfixtures import ball_picks, build_primitive_robot, planes_on


def _campaign(noise_um, poses=6, seed=5):
    twin = make_twin(seed=seed, noise_um=noise_um)
    h = twin.calibration_motors(poses)
    return twin, h, twin.measure(h)


def _session(test, name, twin):
    doc = new_document(test, name)
    return doc, make_session.make_session(doc, twin.nominal, nominal_source="twin nominal")


class TestImport(unittest.TestCase):
    def test_noise_free_campaign_gives_the_twins_true_frames(self):
        # Without CMM noise the three fitted planes are the true ones, so each measured
        # frame is mTb . bTp_true (the twin's own pose solver) to rounding.
        twin, h, measured = _campaign(noise_um=0.0)
        doc, session = _session(self, "SessionExact", twin)
        objects = make_measurements.import_measurements(session, measured, (np.arange(len(h)), h))
        self.assertEqual([o.Pose for o in objects], list(range(len(h))))
        self.assertEqual(doc.UndoNames[0], "Import measurements")
        true = twin.true_pose(h)
        for obj, bTp in zip(objects, true):
            self.assertEqual(obj.Proxy.Type, "ThreePlanes::Measurement")
            self.assertEqual(obj.IsHome, obj.Pose == 0)
            np.testing.assert_allclose(obj.MotorDisplacements, h[obj.Pose], rtol=0, atol=0)
            np.testing.assert_allclose(placement_matrix(obj.MeasuredFrame), twin.mTb @ bTp,
                                       atol=1e-9)
            np.testing.assert_allclose(placement_matrix(obj.RelativePose), bTp, atol=1e-9)
            self.assertLess(obj.AlphaFlatness, 1e-9)
            n_beta = twin.mTb[:3, :3] @ bTp[:3, :3] @ twin.plane_normals[1]
            np.testing.assert_allclose(tuple(obj.BetaFitNormal), n_beta, atol=1e-12)
        self.assertEqual(len(objects[0].AlphaPoints), twin.points_per_plane)
        self.assertEqual(len(objects[0].GammaVectors), twin.points_per_plane)

    def test_planes_given_as_cmm_fitted_features(self):
        # DMIS/QIF output often holds only the fitted planes (point + normal), no points.
        twin, h, measured = _campaign(noise_um=0.0, poses=3)
        features = Measurements([PlanePoints(p.pose, p.label, np.zeros((0, 3)), source="dmis",
                                             fitted=(p.xyz.mean(axis=0), p.ijk[0]))
                                 for p in measured.planes])
        doc, session = _session(self, "SessionFeatures", twin)
        objects = make_measurements.import_measurements(session, features, (np.arange(len(h)), h))
        for obj, bTp in zip(objects, twin.true_pose(h)):
            self.assertEqual(list(obj.AlphaPoints), [])
            self.assertEqual(len(obj.AlphaFeature), 6)
            self.assertEqual(obj.AlphaFlatness, -1.0)  # unknown without points
            np.testing.assert_allclose(placement_matrix(obj.RelativePose), bTp, atol=1e-9)

    def test_noisy_campaign_frames_within_the_noise(self):
        # 1 um noise, 4 random points per plane on patches 4-25 mm from the corner: a
        # plane tilts by up to ~3e-4 rad and an origin moves a few um (condition 1.5); a
        # relative pose adds the home frame's errors. Over 6 poses x 9 entries, 1.5e-3 rad
        # and 50 um bound the noise; a wrong sign or frame convention errs by O(1).
        twin, h, measured = _campaign(noise_um=1.0)
        doc, session = _session(self, "SessionNoisy", twin)
        objects = make_measurements.import_measurements(session, measured, (np.arange(len(h)), h))
        for obj, bTp in zip(objects, twin.true_pose(h)):
            T = placement_matrix(obj.RelativePose)
            self.assertLess(np.max(np.abs(T[:3, 3] - bTp[:3, 3])), 0.05)
            self.assertLess(np.max(np.abs(T[:3, :3] - bTp[:3, :3])), 1.5e-3)
            self.assertGreater(obj.GammaFlatness, 0.0)
            self.assertLess(obj.GammaFlatness, 0.01)

    def test_edited_points_are_refitted_on_recompute(self):
        twin, h, measured = _campaign(noise_um=0.0)
        doc, session = _session(self, "SessionEdit", twin)
        obj = make_measurements.import_measurements(session, measured, (np.arange(len(h)), h))[2]
        before = placement_matrix(obj.MeasuredFrame)
        n = obj.AlphaFitNormal
        obj.AlphaPoints = [p + n * 0.01 for p in obj.AlphaPoints]  # alpha 10 um outward
        doc.recompute()
        # Closed form: the origin solves N x = d; alpha's offset grows by 0.01.
        N = np.array([tuple(getattr(obj, f"{p}FitNormal")) for p in ("Alpha", "Beta", "Gamma")])
        expected = before[:3, 3] + np.linalg.solve(N, [0.01, 0.0, 0.0])
        np.testing.assert_allclose(placement_matrix(obj.MeasuredFrame)[:3, 3], expected,
                                   atol=1e-9)
        np.testing.assert_allclose(placement_matrix(obj.MeasuredFrame)[:3, :3], before[:3, :3],
                                   atol=1e-12)

    def test_adding_poses_updates_the_home_frame_of_all(self):
        twin, h, measured = _campaign(noise_um=1.0, poses=4)
        doc, session = _session(self, "SessionAdd", twin)
        first = Measurements([p for p in measured.planes if p.pose <= 2])
        make_measurements.import_measurements(session, first, (np.arange(3), h[:3]))
        extra_h = np.vstack([h[3:], np.zeros((1, 6))])  # pose 5: a second home measurement
        extra = twin.measure(np.vstack([np.zeros((3, 6)), extra_h]))
        extra = Measurements([p for p in extra.planes if p.pose >= 3])
        objects = make_measurements.import_measurements(
            session, extra, {3: extra_h[0], 4: extra_h[1], 5: extra_h[2]}, replace=False)
        self.assertEqual([o.Pose for o in objects], [0, 1, 2, 3, 4, 5])
        homes = [placement_matrix(o.MeasuredFrame) for o in objects if o.IsHome]
        self.assertEqual(len(homes), 2)
        mean_origin = np.mean([T[:3, 3] for T in homes], axis=0)
        for obj in objects:
            np.testing.assert_allclose(placement_matrix(obj.HomeFrame)[:3, 3], mean_origin,
                                       atol=1e-12)
            rel = invert_transform(placement_matrix(obj.HomeFrame)) @ placement_matrix(
                obj.MeasuredFrame)
            np.testing.assert_allclose(placement_matrix(obj.RelativePose), rel, atol=1e-12)
        with self.assertRaises(InputError) as ctx:
            make_measurements.import_measurements(session, extra, {3: h[3], 4: h[4], 5: h[0]},
                                                  replace=False)
        self.assertIn("already has the 3 poses 3-5 being added", str(ctx.exception))

    def test_files_are_read_with_the_sessions_plane_map(self):
        import os
        import shutil
        import tempfile
        twin, h, measured = _campaign(noise_um=1.0, poses=3)
        folder = tempfile.mkdtemp(prefix="tp-import-")
        self.addCleanup(shutil.rmtree, folder)
        write_simulated_campaign(twin, folder, h)
        points = os.path.join(folder, "points.csv")
        with open(points) as f:  # CMM feature labels instead of the plane names
            text = f.read().replace(",alpha,", ",PLN_A,").replace(",beta,", ",PLN_B,")
        with open(points, "w") as f:
            f.write(text.replace(",gamma,", ",PLN_C,"))
        doc = new_document(self, "SessionFiles")
        session = make_session.make_session(doc, twin.nominal,
                                            plane_map="alpha=PLN_A,beta=PLN_B,gamma=PLN_C")
        objects = make_measurements.import_files(session, points,
                                                 os.path.join(folder, "motors.csv"))
        self.assertEqual([o.Pose for o in objects], [0, 1, 2, 3])
        self.assertEqual(objects[1].Source, points)
        self.assertEqual(doc.UndoNames[0], "Import measurements")
        for obj, bTp in zip(objects, twin.true_pose(h)):
            self.assertLess(np.max(np.abs(placement_matrix(obj.RelativePose)[:3, 3]
                                          - bTp[:3, 3])), 0.05)
        session.PlaneMap = "alpha=PLN_A,beta=PLN_X,gamma=PLN_C"
        with self.assertRaises(InputError) as ctx:
            make_measurements.import_files(session, points, os.path.join(folder, "motors.csv"))
        self.assertIn("PLN_X", str(ctx.exception))
        self.assertEqual(len(session.Group), 4)

    def test_what_the_files_read_as_odd_goes_to_the_callers_diagnostics(self):
        import os
        import shutil
        import tempfile
        twin, h, measured = _campaign(noise_um=1.0, poses=3)
        folder = tempfile.mkdtemp(prefix="tp-import-")
        self.addCleanup(shutil.rmtree, folder)
        write_simulated_campaign(twin, folder, h)
        with open(os.path.join(folder, "notes.txt.bak"), "w") as f:
            f.write("a file of no known type")
        doc = new_document(self, "SessionDiagnostics")
        session = make_session.make_session(doc, twin.nominal)
        found = Diagnostics()
        with warnings.catch_warnings():
            warnings.simplefilter("error", ThreePlanesWarning)  # none escapes the list
            objects = make_measurements.import_files(session, folder,
                                                     os.path.join(folder, "motors.csv"),
                                                     diagnostics=found)
        self.assertEqual(len(objects), 4)
        self.assertTrue(any("notes.txt.bak" in text for text in found.messages(NOTE)),
                        found.messages())

    def test_undo_removes_the_import(self):
        twin, h, measured = _campaign(noise_um=1.0, poses=3)
        doc, session = _session(self, "SessionUndo", twin)
        before = snapshot(doc)
        make_measurements.import_measurements(session, measured, (np.arange(len(h)), h))
        doc.undo()
        self.assertEqual(snapshot(doc), before)
        self.assertEqual(list(session.Group), [])


class TestImportRefused(unittest.TestCase):
    """A bad pose refuses the whole import; previous measurements stay as they were."""

    def setUp(self):
        self.twin, self.h, self.measured = _campaign(noise_um=1.0, poses=5)
        self.doc, self.session = _session(self, "SessionRefused", self.twin)
        self.good = make_measurements.import_measurements(self.session, self.measured,
                                                          (np.arange(len(self.h)), self.h))
        self.before = (snapshot(self.doc), self.doc.UndoCount,
                       [placement_matrix(o.MeasuredFrame) for o in self.good])

    def _refused(self, measurements, motors, words):
        with self.assertRaises(InputError) as ctx:
            make_measurements.import_measurements(self.session, measurements, motors)
        self.assertIn(words, str(ctx.exception))
        self.assertEqual(snapshot(self.doc), self.before[0])
        self.assertEqual(self.doc.UndoCount, self.before[1])
        self.assertFalse(self.doc.HasPendingTransaction)
        self.assertEqual([o.Name for o in self.session.Group], [o.Name for o in self.good])
        for obj, T in zip(self.good, self.before[2]):
            np.testing.assert_array_equal(placement_matrix(obj.MeasuredFrame), T)

    def test_pose_without_gamma(self):
        broken = Measurements([p for p in self.measured.planes
                               if not (p.pose == 4 and p.label == "gamma")])
        self._refused(broken, (np.arange(len(self.h)), self.h), "pose 4: plane gamma")

    def test_pose_without_motor_displacements(self):
        self._refused(self.measured, (np.arange(5), self.h[:5]), "no motor displacements")

    def test_collinear_points(self):
        broken = Measurements(list(self.measured.planes))
        plane = next(p for p in broken.planes if p.pose == 3 and p.label == "beta")
        plane.xyz = plane.xyz[0] + np.outer(np.arange(len(plane.xyz)), [1.0, 2.0, 0.5])
        self._refused(broken, (np.arange(len(self.h)), self.h), "pose 3, plane beta")

    def test_degenerate_planes(self):
        broken = Measurements(list(self.measured.planes))
        alpha = next(p for p in broken.planes if p.pose == 2 and p.label == "alpha")
        gamma = next(p for p in broken.planes if p.pose == 2 and p.label == "gamma")
        gamma.xyz, gamma.ijk = alpha.xyz + 5.0 * alpha.ijk, alpha.ijk  # gamma parallel to alpha
        self._refused(broken, (np.arange(len(self.h)), self.h), "parallel")

    def test_home_not_at_zero(self):
        h = self.h.copy()
        h[0, 2] = 0.5
        self._refused(self.measured, (np.arange(len(h)), h), "pose 0 is the home")

    def test_bad_settings(self):
        with self.assertRaises(InputError):
            make_session.make_session(self.doc, self.twin.nominal, method="fastest")
        with self.assertRaises(InputError):
            make_session.make_session(self.doc, self.twin.nominal, plane_map="alpha=A,delta=B")
        self.assertEqual(snapshot(self.doc), self.before[0])


class TestAddToSession(unittest.TestCase):
    """The panels' one step: a session made when there is none, the poses added, one undo
    step named by the caller; a refusal leaves no session behind."""

    def _nominal(self, twin, robot=None):
        return {"nominal": None if robot is not None else twin.nominal, "robot": robot,
                "nominal_source": "" if robot is not None else "twin nominal"}

    def test_a_new_session_and_its_poses_are_one_undo_step(self):
        twin, h, measured = _campaign(noise_um=1.0, poses=3)
        doc = new_document(self, "AddNewSession")
        session, created = make_measurements.add_to_session(
            doc, None, self._nominal(twin), measured, (np.arange(len(h)), h),
            replace=False, plane_map="alpha=A,beta=B,gamma=C", title="Import probe points")
        self.assertEqual(session.Proxy.Type, "ThreePlanes::Session")
        self.assertEqual(session.NominalSource, "twin nominal")
        self.assertEqual(session.PlaneMap, "alpha=A,beta=B,gamma=C")
        self.assertIsNone(session.Planes)  # the document has no Planes
        self.assertEqual([o.Pose for o in created], [0, 1, 2, 3])
        self.assertEqual([o.Name for o in session.Group], [o.Name for o in created])
        self.assertEqual(doc.UndoNames, ["Import probe points"])
        doc.undo()
        self.assertEqual(snapshot(doc), [])

    def test_a_new_session_takes_the_documents_first_planes(self):
        twin, h, measured = _campaign(noise_um=1.0, poses=3)
        doc = new_document(self, "AddFirstPlanes")
        built, first = robot_with_planes(doc)
        faces = built["faces"]
        make_planes.make_planes(doc, *[(built["end_effector"], faces[n])
                                       for n in ("alpha", "beta", "gamma")], label="Second")
        session, _ = make_measurements.add_to_session(
            doc, None, self._nominal(twin), measured, (np.arange(len(h)), h))
        self.assertIs(session.Planes, first)
        self.assertEqual(session.PlaneMap, "")

    def test_a_new_session_from_a_robot_takes_the_robots_planes(self):
        twin, h, measured = _campaign(noise_um=1.0, poses=3)  # poses 0-3
        doc = new_document(self, "AddRobotPlanes")
        objects = build_primitive_robot(doc, twin.nominal)
        first = planes_on(doc, objects["EndEffector"])
        robots = planes_on(doc, objects["EndEffector"])
        robot = make_robot.make_robot(doc, robots, ball_picks(objects))
        session, _ = make_measurements.add_to_session(
            doc, None, self._nominal(twin, robot), measured, (np.arange(len(h)), h),
            title="New session with 4 recorded poses")
        self.assertIsNot(first, robots)
        self.assertIs(session.Planes, robots)
        self.assertIs(session.Robot, robot)
        self.assertEqual(doc.UndoNames[0], "New session with 4 recorded poses")

    def test_an_existing_session_is_replaced_or_added_to(self):
        twin, h, measured = _campaign(noise_um=1.0, poses=4)  # poses 0-4
        doc, session = _session(self, "AddExisting", twin)
        first = Measurements([p for p in measured.planes if p.pose <= 2])
        rest = Measurements([p for p in measured.planes if p.pose >= 3])
        same, created = make_measurements.add_to_session(
            doc, session, None, first, (np.arange(3), h[:3]), title="Replace 3 recorded poses")
        self.assertIs(same, session)
        self.assertEqual([o.Pose for o in created], [0, 1, 2])
        _, created = make_measurements.add_to_session(
            doc, session, None, rest, {3: h[3], 4: h[4]}, replace=False,
            title="Add 2 recorded poses to Session")
        self.assertEqual([o.Pose for o in created], [0, 1, 2, 3, 4])
        self.assertEqual(doc.UndoNames[:2], ["Add 2 recorded poses to Session",
                                             "Replace 3 recorded poses"])
        _, created = make_measurements.add_to_session(doc, session, None, first,
                                                      (np.arange(3), h[:3]), replace=True)
        self.assertEqual([o.Pose for o in created], [0, 1, 2])
        self.assertEqual(len(session.Group), 3)

    def test_a_refused_import_leaves_no_new_session(self):
        twin, h, measured = _campaign(noise_um=1.0, poses=3)
        doc = new_document(self, "AddRefused")
        with self.assertRaises(InputError) as ctx:
            make_measurements.add_to_session(doc, None, self._nominal(twin), measured,
                                             (np.arange(2), h[:2]), title="Import probe points")
        self.assertIn("no motor displacements", str(ctx.exception))
        self.assertEqual(snapshot(doc), [])
        self.assertEqual(doc.UndoCount, 0)
        self.assertFalse(doc.HasPendingTransaction)

    def test_a_clash_refuses_add_and_the_session_is_unchanged(self):
        twin, h, measured = _campaign(noise_um=1.0, poses=3)
        doc, session = _session(self, "AddClash", twin)
        make_measurements.add_to_session(doc, session, None, measured, (np.arange(len(h)), h))
        before = (snapshot(doc), doc.UndoCount)
        with self.assertRaises(InputError) as ctx:
            make_measurements.add_to_session(doc, session, None, measured,
                                             (np.arange(len(h)), h), replace=False)
        self.assertIn("already has the 4 poses 0-3 being added", str(ctx.exception))
        self.assertEqual((snapshot(doc), doc.UndoCount), before)


class TestCallerTransaction(unittest.TestCase):
    """Inside a transaction the caller opened, make-functions join it: one undo step."""

    def test_steps_join_and_the_caller_commits_or_aborts(self):
        twin, h, measured = _campaign(noise_um=1.0, poses=3)
        doc = new_document(self, "SessionJoin")
        doc.UndoMode = 1
        doc.openTransaction("Script step")
        session = make_session.make_session(doc, twin.nominal)
        make_measurements.import_measurements(session, measured, (np.arange(len(h)), h))
        doc.commitTransaction()
        self.assertEqual(doc.UndoNames, ["Script step"])
        self.assertEqual(len(session.Group), 4)
        before = snapshot(doc)
        doc.openTransaction("Failing step")
        make_session.make_session(doc, twin.nominal, label="Second")
        with self.assertRaises(InputError):
            make_measurements.import_measurements(session, measured, (np.arange(2), h[:2]))
        doc.abortTransaction()  # the caller's decision, as a GUI command does
        self.assertEqual(snapshot(doc), before)
        self.assertEqual(doc.UndoNames, ["Script step"])
        doc.undo()
        self.assertEqual(snapshot(doc), [])


if __name__ == "__main__":
    unittest.main()
