"""How fast the CMM readers read: points per second for CSV, plain ASCII, DMIS and QIF.

Writes synthetic files of a campaign's size (and much larger) to a temporary
folder, reads each a few times and prints the best time. The points lie on
three faces of a block corner with probe vectors, so every reader check runs.
"""

import os
import sys
import tempfile
import time
import warnings

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.formats.load import read_points

NORMALS = np.eye(3)[[2, 0, 1]]  # top +z, side +x, front +y


def face_points(n, rng):
    """``[(label, xyz (n, 3), ijk (n, 3))]`` on the faces z = 0, x = 0, y = 0."""
    faces = []
    for label, normal in zip(("PLN_A", "PLN_B", "PLN_C"), NORMALS):
        xyz = rng.uniform(-50, -1, (n, 3))
        xyz[:, np.argmax(normal)] = rng.normal(0, 0.002, n)
        faces.append((label, xyz, np.tile(normal, (n, 1))))
    return faces


def spec_csv(faces, poses):
    rows = ["pose,plane,x,y,z,i,j,k"]
    for pose in range(poses):
        for label, xyz, ijk in faces:
            rows += [f"{pose},{label},{p[0]:.5f},{p[1]:.5f},{p[2]:.5f},{v[0]:g},{v[1]:g},{v[2]:g}"
                     for p, v in zip(xyz, ijk)]
    return "\n".join(rows) + "\n"


def plain_xyzijk(faces):
    rows = ["XYZIJK METRIC"]
    for label, xyz, ijk in faces:
        rows.append(label)
        rows += [f"{p[0]:.5f} {p[1]:.5f} {p[2]:.5f} {v[0]:g} {v[1]:g} {v[2]:g}"
                 for p, v in zip(xyz, ijk)]
    return "\n".join(rows) + "\n"


def dmis(faces):
    rows = ["UNITS/MM,ANGDEC"]
    for label, xyz, ijk in faces:
        rows.append(f"MEAS/PLANE,F({label}),{len(xyz)}")
        rows += [f"PTMEAS/CART,{p[0]:.5f},{p[1]:.5f},{p[2]:.5f},{v[0]:g},{v[1]:g},{v[2]:g}"
                 for p, v in zip(xyz, ijk)]
        rows.append("ENDMES")
    return "\n".join(rows + ["ENDFIL"]) + "\n"


def qif(faces):
    sets, features = [], []
    for k, (label, xyz, ijk) in enumerate(faces):
        points = " ".join(f"{v:.5f}" for v in xyz.ravel())
        normals = " ".join(f"{v:g}" for v in ijk.ravel())
        sets.append(f'<MeasuredPointSet id="{100 + k}" count="{len(xyz)}"><Points>{points}'
                    f"</Points><Normals>{normals}</Normals></MeasuredPointSet>")
        features.append(f'<PlaneFeatureMeasurement id="{200 + k}"><FeatureItemId>{300 + k}'
                        "</FeatureItemId><PointList><RangePointSetId>"
                        f"{100 + k}</RangePointSetId></PointList></PlaneFeatureMeasurement>")
    items = "".join(f'<PlaneFeatureItem id="{300 + k}"><FeatureName>{label}</FeatureName>'
                    "</PlaneFeatureItem>" for k, (label, _, _) in enumerate(faces))
    return ('<?xml version="1.0"?>\n<QIFDocument xmlns="http://qifstandards.org/xsd/qif3">'
            f"<Features><FeatureItems>{items}</FeatureItems></Features><Results>"
            '<MeasurementResultsSet><MeasurementResults id="1"><MeasuredPointSets>'
            f"{''.join(sets)}</MeasuredPointSets><MeasuredFeatures>{''.join(features)}"
            "</MeasuredFeatures></MeasurementResults></MeasurementResultsSet></Results>"
            "</QIFDocument>\n")


def best_time(path, repeats=3):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("error", ThreePlanesWarning)
            measurements = read_points(path)
        times.append(time.perf_counter() - start)
    return min(times), sum(len(p.xyz) for p in measurements.planes)


def main():
    rng = np.random.default_rng(1)
    print(f"{'file':<34} {'points':>8} {'MB':>6} {'best s':>8} {'points/s':>10}")
    with tempfile.TemporaryDirectory() as folder:
        cases = []
        for per_plane, poses in ((10, 21), (2000, 21)):
            faces = face_points(per_plane, rng)
            cases.append((f"campaign_{per_plane}x3x{poses}.csv", spec_csv(faces, poses)))
        faces = face_points(20000, rng)
        cases += [("plain_20000x3_pose_1.txt", plain_xyzijk(faces)),
                  ("dmis_20000x3_pose_1.dmo", dmis(faces)),
                  ("qif_20000x3_pose_1.qif", qif(faces))]
        faces = face_points(10, rng)
        cases += [("dmis_10x3_pose_1.dmo", dmis(faces)), ("qif_10x3_pose_1.qif", qif(faces))]
        for name, text in cases:
            path = os.path.join(folder, name)
            with open(path, "w", encoding="utf-8") as f:
                f.write(text)
            seconds, points = best_time(path)
            print(f"{name:<34} {points:>8} {os.path.getsize(path) / 1e6:>6.2f} {seconds:>8.4f} "
                  f"{points / seconds:>10.0f}")


if __name__ == "__main__":
    main()
