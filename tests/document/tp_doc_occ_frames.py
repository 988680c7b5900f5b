"""The platform frame against OpenCASCADE: Part.Plane intersections and a real solid's corner.

OCC computes the planes' common point and common line itself (GeomAPI
intersections), independently of the engine's linear algebra; the solid's
faces give outward normals (Face.normalAt) and the corner vertex.
"""
import unittest

import numpy as np

import FreeCAD
import Part
from FreeCAD import Vector

from ThreePlanesWorkbench.engine.measure import frames
from ThreePlanesWorkbench.engine.measure.campaign_frames import measured_frames
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints


def vec(v):
    return Vector(*map(float, v))


def arr(v):
    return np.array([v.x, v.y, v.z])


class TestFrameAgainstOpenCascade(unittest.TestCase):
    def test_origin_and_axes_are_the_occ_intersections_of_three_planes(self):
        rng = np.random.default_rng(41)
        checked = 0
        for trial in range(12):
            normals = rng.normal(size=(3, 3))
            normals /= np.linalg.norm(normals, axis=1, keepdims=True)
            geo = frames.frame_geometry(*normals)
            if min(geo["angle_ab"], geo["angle_ag"], geo["angle_bg"], geo["out_of_plane"]) < 20:
                continue
            points = rng.uniform(-100, 100, (3, 3))
            T = frames.platform_frame(points[0], normals[0], points[1], normals[1],
                                      points[2], normals[2])
            a, b, g = (Part.Plane(vec(p), vec(n)) for p, n in zip(points, normals))
            line = a.intersectSS(b)[0]                  # OCC: alpha ^ beta, the X axis
            hit, _ = line.intersectCS(g)                # OCC: that line meets gamma: the origin
            self.assertEqual(len(hit), 1)
            origin = np.array([hit[0].X, hit[0].Y, hit[0].Z])
            # OCC's intersections are accurate to its confusion tolerance (1e-7 mm).
            np.testing.assert_allclose(T[:3, 3], origin, atol=1e-7)
            direction = arr(line.Direction)
            self.assertAlmostEqual(abs(direction @ T[:3, 0]), 1.0, places=12)
            # The SPEC's sign: X along n_beta x n_alpha, taken from OCC's own plane axes.
            self.assertGreater(T[:3, 0] @ np.cross(arr(b.Axis), arr(a.Axis)), 0)
            np.testing.assert_allclose(T[:3, 2], arr(a.Axis), atol=1e-15)
            # Y lies in alpha: OCC's alpha ^ (plane through the origin normal to X).
            y_line = a.intersectSS(Part.Plane(vec(origin), vec(T[:3, 0])))[0]
            self.assertAlmostEqual(abs(arr(y_line.Direction) @ T[:3, 1]), 1.0, places=12)
            checked += 1
        self.assertGreaterEqual(checked, 3)

    def test_corner_of_a_placed_solid_from_probe_points_on_its_faces(self):
        # A tetrahedron with a non-orthogonal corner at V0, placed somewhere in {m}.
        V = [Vector(0, 0, 0), Vector(60, 5, 3), Vector(8, 50, -4), Vector(6, 7, 45)]
        faces = [Part.Face(Part.makePolygon([V[i], V[j], V[k], V[i]]))
                 for i, j, k in ((0, 1, 2), (0, 2, 3), (0, 3, 1), (1, 3, 2))]
        solid = Part.Solid(Part.Shell(faces))
        if solid.Volume < 0:
            solid.reverse()
        placement = FreeCAD.Placement(Vector(250, -120, 80),
                                      FreeCAD.Rotation(Vector(1, 2, 3), 37.0))
        solid.Placement = placement
        corner = solid.Placement.multVec(V[0])
        at_corner = [f for f in solid.Faces
                     if any(v.Point.distanceToPoint(corner) < 1e-9 for v in f.Vertexes)]
        self.assertEqual(len(at_corner), 3)
        rng = np.random.default_rng(42)
        m_ijk, m_bare = Measurements(), Measurements()
        labelled = {}
        for name, face in zip(("alpha", "beta", "gamma"), at_corner):
            verts = [arr(v.Point) for v in face.Vertexes]
            w = rng.dirichlet([1, 1, 1], 6)                 # points inside the face
            xyz = w @ np.array(verts)
            ijk = np.array([arr(face.normalAt(*face.Surface.parameter(vec(p)))) for p in xyz])
            for p in xyz:                                   # OCC confirms they are on the face
                self.assertLess(face.distToShape(Part.Vertex(vec(p)))[0], 1e-9)
            m_ijk.add(PlanePoints(0, name, xyz, ijk))
            m_bare.add(PlanePoints(0, name, xyz))
            labelled[name] = face
        for m in (m_ijk, m_bare):
            T = measured_frames(m)[0]
            np.testing.assert_allclose(T[:3, 3], arr(corner), atol=1e-9)
            n_a = arr(labelled["alpha"].normalAt(0.5, 0.5))
            n_b = arr(labelled["beta"].normalAt(0.5, 0.5))
            np.testing.assert_allclose(T[:3, 2], n_a, atol=1e-12)  # outward, as OCC says
            x = np.cross(n_b, n_a)
            np.testing.assert_allclose(T[:3, 0], x / np.linalg.norm(x), atol=1e-12)
        # The common edge of alpha and beta is the X axis.
        edge = [e for e in labelled["alpha"].Edges
                if any(e.isSame(f) for f in labelled["beta"].Edges)][0]
        d = arr(edge.Vertexes[1].Point) - arr(edge.Vertexes[0].Point)
        self.assertAlmostEqual(abs(d @ T[:3, 0]) / np.linalg.norm(d), 1.0, places=12)

    def test_placement_moves_the_frame_by_the_placement(self):
        rng = np.random.default_rng(43)
        normals = np.array([[0, 0, 1.0], [0, 0.9, 0.3], [0.95, 0.1, 0.2]])
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        points = rng.uniform(-10, 10, (3, 3))
        T = frames.platform_frame(points[0], normals[0], points[1], normals[1],
                                  points[2], normals[2])
        placement = FreeCAD.Placement(Vector(5, 6, 7), FreeCAD.Rotation(20, -30, 40))
        G = np.array(placement.toMatrix().A).reshape(4, 4)
        moved = [Part.Plane(vec(p), vec(n)) for p, n in zip(points, normals)]
        for plane in moved:
            plane.transform(placement.toMatrix())
        TG = frames.platform_frame(*[v for plane in moved
                                     for v in (arr(plane.Position), arr(plane.Axis))])
        np.testing.assert_allclose(TG, G @ T, atol=1e-12)


if __name__ == "__main__":
    unittest.main()
