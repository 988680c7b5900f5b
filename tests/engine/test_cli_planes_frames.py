"""`planes` and `frames` on real files, run as the SPEC's command line (exit codes, outputs)."""
import csv

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure.rotations import (invert_transform, matrix_to_pose,
                                                           pose_to_matrix)
from ThreePlanesWorkbench.formats.tables import read_poses
from cli_runner import run_cli
from three_plane_corner import NORMALS, face_edges

MTB = pose_to_matrix([300, 200, 100, 10, 20, 30])
POSES = {0: [0] * 6, 1: [1, 2, 3, 4, 5, 6], 2: [-2, 1, 0, -3, 2, 1], 3: [0] * 6}


def face_points(name, rng, n=5):
    """``n`` random points on face ``name`` of the corner, {p} coordinates."""
    edges = face_edges(name)
    st = rng.uniform(5, 30, (n, 2))
    return st[:, :1] * edges[0] + st[:, 1:] * edges[1]


def write_points(path, labels=None, poses=POSES, ijk=True, home_error=None):
    """A SPEC points CSV of the corner at each pose (noise-free, 5 points per plane).

    ``home_error``: pose -> extra transform applied to that pose's frame (to make
    two home measurements differ). Returns the true mTp of each pose.
    """
    rng = np.random.default_rng(31)
    labels = labels or {n: n.upper() for n in NORMALS}
    truth = {}
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["pose", "plane", "x", "y", "z"] + (["i", "j", "k"] if ijk else []))
        for pose, vec in poses.items():
            T = MTB @ pose_to_matrix(vec)
            if home_error and pose in home_error:
                T = T @ home_error[pose]
            truth[pose] = T
            for name in NORMALS:
                for p in face_points(name, rng) @ T[:3, :3].T + T[:3, 3]:
                    row = [pose, labels[name], *(repr(float(v)) for v in p)]
                    w.writerow(row + ([repr(float(v)) for v in T[:3, :3] @ NORMALS[name]]
                                      if ijk else []))
    return truth


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_planes_writes_one_row_per_plane_with_the_spec_columns(tmp_path):
    pts = tmp_path / "points.csv"
    truth = write_points(pts, labels={"alpha": "PLN_A", "beta": "PLN_B", "gamma": "PLN_C"},
                         ijk=False)
    out = tmp_path / "planes.csv"
    res = run_cli("planes", "--points", pts, "--out", out)
    assert res.returncode == 0, res.stderr
    header = out.read_text().splitlines()[0].split(",")
    assert header[:11] == ["pose", "plane", "x", "y", "z", "i", "j", "k", "points", "flatness",
                           "rms"]
    rows = read_rows(out)
    assert len(rows) == 4 * 3
    # Without MAP labels stay; the normal signs come from the other faces of the corner.
    assert {r["plane"] for r in rows} == {"PLN_A", "PLN_B", "PLN_C"}
    names = {"PLN_A": "alpha", "PLN_B": "beta", "PLN_C": "gamma"}
    for r in rows:
        T = truth[int(r["pose"])]
        normal = np.array([float(r[c]) for c in "ijk"])
        np.testing.assert_allclose(normal, T[:3, :3] @ NORMALS[names[r["plane"]]], atol=1e-12)
        point = np.array([float(r[c]) for c in "xyz"])
        assert abs(normal @ (point - T[:3, 3])) < 1e-10      # on the plane through the corner
        assert int(r["points"]) == 5
        assert float(r["flatness"]) < 1e-10 and float(r["rms"]) < 1e-10
        assert float(r["minimum_zone"]) <= float(r["flatness"]) + 1e-15
    mapped = tmp_path / "mapped.csv"
    res = run_cli("planes", "--points", pts, "--planes", "alpha=PLN_A,beta=PLN_B,gamma=PLN_C",
                  "--out", mapped)
    assert res.returncode == 0, res.stderr
    assert {r["plane"] for r in read_rows(mapped)} == {"alpha", "beta", "gamma"}


def test_frames_relative_absolute_and_uncertainty(tmp_path):
    pts = tmp_path / "points.csv"
    truth = write_points(pts)
    out, absolute, unc = tmp_path / "poses.csv", tmp_path / "abs.csv", tmp_path / "u.csv"
    res = run_cli("frames", "--points", pts, "--out", out, "--uncertainty", unc,
                  "--sigma", "0.001")
    assert res.returncode == 0, res.stderr
    poses, vectors = read_poses(str(out))
    assert poses.tolist() == [0, 1, 2, 3]
    np.testing.assert_allclose(vectors, np.array(list(POSES.values()), float), atol=1e-9)
    assert out.read_text().splitlines()[0] == "pose,x,y,z,phi,theta,psi"
    u = read_rows(unc)
    assert [float(u[0][c]) for c in ("u_x", "u_psi")] == [0.0, 0.0]   # home relative to itself
    assert all(float(u[1][c]) > 0 for c in ("u_x", "u_y", "u_z", "u_phi", "u_theta", "u_psi"))
    res = run_cli("frames", "--points", pts, "--absolute", "--out", absolute)
    assert res.returncode == 0, res.stderr
    _, vectors = read_poses(str(absolute))
    np.testing.assert_allclose(vectors, matrix_to_pose(np.stack(list(truth.values()))),
                               atol=1e-9)


def test_frames_averages_every_zero_displacement_pose_as_home(tmp_path):
    pts = tmp_path / "points.csv"
    # Pose 3 is a second home measurement, off by 0.2 deg about z and 10 um in x.
    err = pose_to_matrix([0.01, 0, 0, 0.2, 0, 0])
    truth = write_points(pts, home_error={3: err})
    motors = tmp_path / "motors.csv"
    motors.write_text("pose,h1,h2,h3,h4,h5,h6\n0,0,0,0,0,0,0\n1,1,1,1,1,1,1\n"
                      "2,2,2,2,2,2,2\n3,0,0,0,0,0,0\n")
    out = tmp_path / "poses.csv"
    res = run_cli("frames", "--points", pts, "--motors", motors, "--out", out)
    assert res.returncode == 0, res.stderr
    _, vectors = read_poses(str(out))
    # Home = the mean of poses 0 and 3: half the error (rotation about z commutes here).
    half = pose_to_matrix([0.005, 0, 0, 0.1, 0, 0])
    expected = matrix_to_pose(invert_transform(MTB @ half) @ np.stack(list(truth.values())))
    np.testing.assert_allclose(vectors, expected, atol=1e-9)


def test_bad_point_exits_2_names_file_and_line_and_writes_nothing(tmp_path):
    pts = tmp_path / "points.csv"
    write_points(pts)
    lines = pts.read_text().splitlines()
    lines[9] = lines[7]                        # line 10 repeats line 8 (both beta, pose 0)
    pts.write_text("\n".join(lines) + "\n")
    out = tmp_path / "poses.csv"
    out.write_text("previous\n")
    for command in ("frames", "planes"):
        res = run_cli(command, "--points", pts, "--out", out)
        assert res.returncode == 2
        err = res.stderr.strip().splitlines()
        assert len(err) == 1
        assert err[0] == (f"error: {pts}:10: pose 0, plane beta: point 4 repeats point 2 "
                          "(given twice)")
        assert out.read_text() == "previous\n"


def test_missing_home_exits_2(tmp_path):
    pts = tmp_path / "points.csv"
    out = tmp_path / "poses.csv"
    # Pose 0 missing and no motors: no home.
    write_points(pts, poses={1: [1, 2, 3, 4, 5, 6], 2: [0] * 6})
    res = run_cli("frames", "--points", pts, "--out", out)
    assert res.returncode == 2
    assert "no home measurement: pose 0 is missing" in res.stderr
    assert not out.exists()


@pytest.mark.parametrize("gamma_normal, message", [
    ([0.0, np.sin(np.radians(0.3)), np.cos(np.radians(0.3))], "planes alpha and gamma are nearly "
                                                              "parallel (alpha-beta"),
])
def test_nearly_parallel_planes_exit_2_with_angles(tmp_path, gamma_normal, message):
    pts = tmp_path / "points.csv"
    rng = np.random.default_rng(5)
    rows = ["pose,plane,x,y,z,i,j,k"]
    planes = {"alpha": ([0, 0, 1.0], [0, 0, 0]), "beta": (NORMALS["beta"], [0, 0, 0]),
              "gamma": (gamma_normal, [0, 0, -20])}
    for name, (nrm, p0) in planes.items():
        nrm = np.asarray(nrm, float)
        u = np.cross(nrm, [1.0, 0, 0] if abs(nrm[0]) < 0.9 else [0, 1.0, 0])
        u /= np.linalg.norm(u)
        v = np.cross(nrm, u)
        for a, b in rng.uniform(-10, 10, (4, 2)):
            p = np.asarray(p0) + a * u + b * v
            rows.append(",".join(["0", name, *(repr(float(v)) for v in (*p, *nrm))]))
    pts.write_text("\n".join(rows) + "\n")
    out = tmp_path / "poses.csv"
    res = run_cli("frames", "--points", pts, "--out", out)
    assert res.returncode == 2
    assert message in res.stderr and "deg" in res.stderr and str(pts) in res.stderr
    assert not out.exists()
