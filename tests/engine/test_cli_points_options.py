"""--units and --pose, shared by planes, frames and calibrate, reach the readers."""

import numpy as np
from cli_runner import run_cli


def write_plain_export(path):
    """A plain 3-column export of one plane (no units declared): z = 1 in the file's units."""
    rng = np.random.default_rng(0)
    xy = rng.uniform(0, 2, (5, 2))
    lines = ["PLN_A"] + [f"{x:.6f} {y:.6f} 1.0" for x, y in xy]
    path.write_text("\n".join(lines) + "\n")


def test_units_inch_scales_points_and_pose_renumbers(tmp_path):
    src = tmp_path / "alpha_export.txt"
    write_plain_export(src)
    out_mm = tmp_path / "mm.csv"
    out_in = tmp_path / "in.csv"
    assert run_cli("planes", "--points", str(src), "--pose", "7", "--out", str(out_mm)).returncode == 0
    res = run_cli("planes", "--points", str(src), "--pose", "7", "--units", "inch",
                  "--out", str(out_in))
    assert res.returncode == 0, res.stderr
    header, row_mm = out_mm.read_text().splitlines()[:2]
    row_in = out_in.read_text().splitlines()[1]
    cols = header.split(",")
    z = cols.index("z")
    assert row_mm.split(",")[0] == "7" and row_in.split(",")[0] == "7"
    assert abs(float(row_mm.split(",")[z]) - 1.0) < 1e-9
    assert abs(float(row_in.split(",")[z]) - 25.4) < 1e-9  # 1 inch = 25.4 mm exactly
