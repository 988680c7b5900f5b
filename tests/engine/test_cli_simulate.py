"""``simulate`` on the command line: the SPEC's files, and exit 2 with nothing written on bad input."""
import numpy as np
import pytest
from cli_runner import one_error_line, run_cli

from ThreePlanesWorkbench.core.plane_map import map_planes
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.formats.tables import read_motors


def _run(*args):
    return run_cli("simulate", *args)


def test_simulate_writes_a_campaign(tmp_path):
    out = tmp_path / "campaign"
    proc = _run("--out", str(out), "--poses", "3", "--seed", "2", "--outliers", "1")
    assert proc.returncode == 0, proc.stderr
    assert "wrote 4 poses" in proc.stdout
    m = map_planes(read_points([str(out / "points.csv")])).require_planes()
    assert sorted(m.by_pose()) == [0, 1, 2, 3]
    assert all(len(p.xyz) == 4 and p.ijk is not None for p in m.planes)
    poses, h = read_motors(str(out / "motors.csv"))
    assert np.all(h[0] == 0.0) and np.all(np.abs(h[1:]) > 0)
    # Same seed, same files: the campaign is reproducible.
    again = tmp_path / "again"
    assert _run("--out", str(again), "--poses", "3", "--seed", "2", "--outliers", "1").returncode == 0
    assert (out / "points.csv").read_text() == (again / "points.csv").read_text()


def test_simulate_layout_option_places_the_points(tmp_path):
    import json

    from ThreePlanesWorkbench.engine.simulate.plane_corner import PATCH_RANGE_MM
    from ThreePlanesWorkbench.engine.simulate.twin import make_twin
    spread_dir, random_dir = tmp_path / "spread", tmp_path / "random"
    proc = _run("--out", str(spread_dir), "--poses", "5", "--seed", "3")
    assert proc.returncode == 0 and "spread layout" in proc.stdout, proc.stderr
    proc = _run("--out", str(random_dir), "--poses", "5", "--seed", "3", "--layout", "random")
    assert proc.returncode == 0 and "random layout" in proc.stdout, proc.stderr
    twin = make_twin(seed=3)      # the same truth and CMM frame as the CLI's
    size = PATCH_RANGE_MM[1] - PATCH_RANGE_MM[0]
    smallest = {}
    for folder in (spread_dir, random_dir):
        assert json.loads((folder / "truth.json").read_text())["layout"] == folder.name
        _, h = read_motors(str(folder / "motors.csv"))
        poses = twin.mTb @ twin.true_pose(h)
        values = []
        for plane in map_planes(read_points([str(folder / "points.csv")])).planes:
            local = (plane.xyz - poses[plane.pose][:3, 3]) @ poses[plane.pose][:3, :3]
            k = ("alpha", "beta", "gamma").index(plane.label)
            s = np.linalg.lstsq(twin.edges[k].T, local.T, rcond=None)[0].T
            values.append(np.linalg.svd(s - s.mean(axis=0), compute_uv=False)[-1])
        smallest[folder.name] = min(values) / size
    # Spread: never below 0.467 patch (test_twin), less the 1 um noise; random: 18
    # planes of uniform points, whose worst is far thinner on this seed.
    assert smallest["spread"] > 0.45, smallest
    assert smallest["random"] < 0.3, smallest
    proc = _run("--out", str(tmp_path / "bad"), "--layout", "grid")
    assert proc.returncode == 2 and "--layout" in proc.stderr
    assert not (tmp_path / "bad").exists()


def test_simulate_bad_input_exits_2_and_writes_nothing(tmp_path):
    out = tmp_path / "nothing"
    for args in (["--poses", "0"], ["--points-per-plane", "2"], ["--noise-um", "-1"],
                 ["--outliers", "100000"]):
        proc = _run("--out", str(out), *args)
        assert proc.returncode == 2, (args, proc.stderr)
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ")
        assert not out.exists()
    blocker = tmp_path / "file"
    blocker.write_text("x")
    proc = _run("--out", str(blocker))
    assert proc.returncode == 2 and str(blocker) in proc.stderr
    assert blocker.read_text() == "x"


@pytest.mark.parametrize("args, named", [
    (["--load-n", "1e9"], "--load-n"),          # was a RuntimeError traceback
    (["--points-per-plane", "10000", "--poses", "100000"], "--points-per-plane"),  # was OOM
    (["--poses", "100000", "--repeat-home", "1"], "--repeat-home"),
    (["--outlier-um", "1e308", "--outliers", "3"], "--outlier-um"),
    (["--drift-um", "1e9"], "--drift-um"),
    (["--translation", "500"], "500"),
])
def test_a_failed_simulate_leaves_no_folder(tmp_path, args, named):
    out = tmp_path / "deep" / "twin"
    line = one_error_line(run_cli("simulate", "--out", out, *args))
    assert named in line
    assert not (tmp_path / "deep").exists()
