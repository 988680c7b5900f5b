"""SPEC.md section 3 on bad input, command by command, as a hostile user tries it.

Every case must end with exit status 2, exactly one line on stderr that names
the offending file (or the --out that cannot be written), no traceback, and
nothing written to ``--out``: neither a new file nor a change to an existing
one. The commands run in-process through the real dispatcher
(``ThreePlanesWorkbench.cli.main``) to keep the table fast; two subprocess
tests check the same through ``python3 -m ThreePlanesWorkbench``.

The inputs are a digital-twin campaign and files derived from it by one
targeted edit each (a wrong header, a NaN, a duplicated row, ...).
"""
import json
import os
import subprocess
import sys

import pytest

from ThreePlanesWorkbench import cli
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters
from ThreePlanesWorkbench.usecases.simulated_campaign import write_simulated_campaign

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DMIS_MAP = "alpha=PLN_A,beta=PLN_B,gamma=PLN_G"
DMIS_LABELS = {"alpha": "PLN_A", "beta": "PLN_B", "gamma": "PLN_G"}
POSES = 11  # besides home: more than the seed method's 9 parameters per link
#: Lines of the twin's points CSV: the header, then (home + POSES) x 3 planes x 4 points.
POINTS_LINES = 1 + (POSES + 1) * 3 * 4
SIMULATOR = "tpsim://q?time_factor=0"


def _lines(path):
    with open(path) as f:
        return f.read().splitlines()


def _replace_field(line, index, value):
    fields = line.split(",")
    fields[index] = value
    return ",".join(fields)


def _write(folder, name, lines):
    path = folder / name
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def _dmis(points_lines):
    """``{pose: DMIS text}`` from a SPEC points CSV with i,j,k (one file per pose)."""
    header = points_lines[0].split(",")
    col = {name: header.index(name) for name in ("pose", "plane", "x", "y", "z", "i", "j", "k")}
    poses = {}
    for line in points_lines[1:]:
        f = line.split(",")
        poses.setdefault(int(f[col["pose"]]), {}).setdefault(f[col["plane"]], []).append(f)
    texts = {}
    for pose, planes in poses.items():
        out = [f"DMISMN/'twin pose {pose}', 5.2", "UNITS/MM, ANGDEC"]
        for plane, rows in planes.items():
            out.append(f"MEAS/PLANE, F({DMIS_LABELS[plane]}), {len(rows)}")
            out += ["  PTMEAS/CART, " + ", ".join(r[col[c]] for c in "xyzijk") for r in rows]
            out.append("ENDMES")
        texts[pose] = "\n".join(out + ["ENDFIL"]) + "\n"
    return texts


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Good campaign files (``good``) and bad variants (``bad``: name -> path)."""
    folder = tmp_path_factory.mktemp("campaign")
    twin = make_twin(seed=7)
    write_simulated_campaign(twin, str(folder), twin.calibration_motors(POSES))
    good = {"points": str(folder / "points.csv"), "motors": str(folder / "motors.csv"),
            "nominal": str(folder / "nominal.json"), "params": str(folder / "truth.json"),
            "poses": str(folder / "true_poses.csv")}
    bad_dir = tmp_path_factory.mktemp("bad")
    pts, mot, pos = _lines(good["points"]), _lines(good["motors"]), _lines(good["poses"])
    nominal = json.loads(open(good["nominal"]).read())
    bad = {"missing": str(bad_dir / "does_not_exist.csv"),
           "empty": _write(bad_dir, "empty.csv", [])}
    # Probe points (line 6 is a data row of pose 0; column 3 is y).
    bad["pts_header"] = _write(bad_dir, "pts_header.csv", ["pose,plane,x,y,q"] + pts[1:])
    bad["pts_text"] = _write(bad_dir, "pts_text.csv",
                             pts[:5] + [_replace_field(pts[5], 3, "abc")] + pts[6:])
    bad["pts_nan"] = _write(bad_dir, "pts_nan.csv",
                            pts[:5] + [_replace_field(pts[5], 3, "nan")] + pts[6:])
    bad["pts_no_gamma"] = _write(bad_dir, "pts_no_gamma.csv",
                                 [r for r in pts if not r.startswith("3,gamma,")])
    bad["pts_no_home"] = _write(bad_dir, "pts_no_home.csv",
                                [r for r in pts if not r.startswith("0,")])
    # Pose 3's points pasted again after the last pose. Rows may come in any order
    # (SPEC 2 sets none), so the copy joins pose 3's planes: its points repeat those
    # already given, which is refused at the first repeated point.
    assert len(pts) == POINTS_LINES
    bad["pts_dup_block"] = _write(bad_dir, "pts_dup_block.csv",
                                  pts + [r for r in pts if r.startswith("3,")])
    dmis = bad_dir / "dmis_dup"
    dmis.mkdir()
    for pose, text in _dmis(pts).items():
        (dmis / f"pose_{pose}.dmi").write_text(text)
    (dmis / "again_pose_3.dmi").write_text(_dmis(pts)[3])  # pose 3 a second time
    bad["dmis_dup"] = str(dmis)
    # Motor displacements (line 4 is pose 2, line 7 pose 5, line 8 pose 6).
    bad["mot_header"] = _write(bad_dir, "mot_header.csv", ["pose,h1,h2,h3,h4,h5,h7"] + mot[1:])
    bad["mot_text"] = _write(bad_dir, "mot_text.csv",
                             mot[:3] + [_replace_field(mot[3], 2, "x")] + mot[4:])
    bad["mot_nan"] = _write(bad_dir, "mot_nan.csv",
                            mot[:3] + [_replace_field(mot[3], 2, "NaN")] + mot[4:])
    bad["mot_dup"] = _write(bad_dir, "mot_dup.csv", mot + [mot[3]])
    bad["mot_no_pose5"] = _write(bad_dir, "mot_no_pose5.csv",
                                 [r for r in mot if not r.startswith("5,")])
    bad["mot_home_moved"] = _write(bad_dir, "mot_home_moved.csv",
                                   [mot[0], _replace_field(mot[1], 1, "1.0")] + mot[2:])
    swapped = list(mot)
    swapped[6] = "5," + mot[7].split(",", 1)[1]
    swapped[7] = "6," + mot[6].split(",", 1)[1]
    bad["mot_swapped"] = _write(bad_dir, "mot_swapped.csv", swapped)
    bad["mot_far"] = _write(bad_dir, "mot_far.csv",
                            mot[:6] + [_replace_field(mot[6], 1, "300")] + mot[7:])
    # Poses.
    bad["pos_header"] = _write(bad_dir, "pos_header.csv", ["pose,x,y,z,phi,theta,rho"] + pos[1:])
    bad["pos_text"] = _write(bad_dir, "pos_text.csv",
                             pos[:3] + [_replace_field(pos[3], 2, "zz")] + pos[4:])
    bad["pos_nan"] = _write(bad_dir, "pos_nan.csv",
                            pos[:3] + [_replace_field(pos[3], 2, "nan")] + pos[4:])
    bad["pos_dup"] = _write(bad_dir, "pos_dup.csv", pos + [pos[3]])
    bad["pos_unreachable"] = _write(bad_dir, "pos_unreachable.csv", pos + ["50,300,0,0,0,0,0"])
    # Beyond floating point: the inverse kinematics' arithmetic overflows to NaN.
    bad["pos_overflow"] = _write(bad_dir, "pos_overflow.csv", pos + ["50,1e308,0,0,0,0,0"])
    bad["pos_negative"] = _write(bad_dir, "pos_negative.csv", pos + ["-1,0,0,0,0,0,0"])
    bad["pos_huge_number"] = _write(bad_dir, "pos_huge_number.csv",
                                    pos + ["99999999999999999999999,0,0,0,0,0,0"])
    latin1 = bad_dir / "pos_latin1.csv"
    latin1.write_bytes(("\n".join(pos[:3]) + "\n3,0,0,0,0,0,0 \xe9t\xe9\n").encode("latin-1"))
    bad["pos_latin1"] = str(latin1)
    # Robot parameters.
    five = dict(nominal, links=nominal["links"][:5])
    bad["json_5_links"] = _write(bad_dir, "five_links.json", [json.dumps(five)])
    bad["json_broken"] = _write(bad_dir, "broken.json", [json.dumps(nominal)[:-3]])
    return good, bad, folder


#: (command, extra options, slots with input files, output suffix).
COMMANDS = {
    "planes": (["planes"], ("points",), ".csv"),
    "frames": (["frames"], ("points",), ".csv"),
    "frames_absolute": (["frames", "--absolute"], ("points",), ".csv"),
    "calibrate_full": (["calibrate"], ("points", "motors", "nominal"), ".json"),
    "calibrate_seed": (["calibrate", "--method", "seed"], ("points", "motors", "nominal"),
                       ".json"),
    "ik": (["ik"], ("params", "poses"), ".csv"),
    "fk": (["fk"], ("params", "motors"), ".csv"),
    "plan": (["plan", "--count", "4", "--candidates", "100", "--random-plans", "0"],
             ("nominal",), ".csv"),
}

POINTS_CASES = ["missing", "empty", "pts_header", "pts_text", "pts_nan", "dmis_dup",
                "pts_dup_block"]
MOTORS_CASES = ["missing", "empty", "mot_header", "mot_text", "mot_nan", "mot_dup"]
CALIBRATE_MOTORS_CASES = ["mot_no_pose5", "mot_home_moved", "mot_swapped", "mot_far"]
POSES_CASES = ["missing", "empty", "pos_header", "pos_text", "pos_nan", "pos_dup",
               "pos_unreachable", "pos_overflow", "pos_negative", "pos_huge_number",
               "pos_latin1"]
JSON_CASES = ["missing", "json_5_links", "json_broken"]

#: (command, slot, bad input name, --planes MAP or None)
CASES = (
    [(c, "points", b, DMIS_MAP if b == "dmis_dup" else None)
     for c in COMMANDS if "points" in COMMANDS[c][1] for b in POINTS_CASES]
    + [(c, "points", b, None) for c in ("frames", "frames_absolute", "calibrate_full",
                                        "calibrate_seed") for b in ("pts_no_gamma",
                                                                    "pts_no_home")
       if (c, b) != ("frames_absolute", "pts_no_home")]  # mTp(k) needs no home
    + [(c, "motors", b, None) for c in ("calibrate_full", "calibrate_seed", "fk")
       for b in MOTORS_CASES]
    + [(c, "motors", b, None) for c in ("calibrate_full", "calibrate_seed")
       for b in CALIBRATE_MOTORS_CASES]
    + [("ik", "poses", b, None) for b in POSES_CASES]
    + [(c, slot, b, None) for c, (_, slots, _) in COMMANDS.items()
       for slot in slots if slot in ("nominal", "params") for b in JSON_CASES]
)


#: Where the message must point for some cases: ``file:LINE: ...`` prefixes (any of).
#: Motors and poses: line 1 the header, line k + 2 pose k; line 14 a row appended.
LOCATIONS = {
    "pts_text": (":6: ",), "pts_nan": (":6: ",), "pts_header": (":1: ",),
    "pts_dup_block": (f":{POINTS_LINES + 1}: pose 3, plane alpha: point 5 repeats point 1",),
    "mot_text": (":4: ",), "mot_nan": (":4: ",), "mot_dup": (":14: ",), "mot_header": (":1: ",),
    "mot_home_moved": (":2: ",), "mot_far": (":7: pose 5",),
    # The full method names the pose that fits worst: either of the two swapped (the
    # seed method's per-link fits spread the damage: its worst pose may be another).
    "mot_swapped": (":7: pose 5", ":8: pose 6"),
    "pos_text": (":4: ",), "pos_nan": (":4: ",), "pos_dup": (":14: ",),
    "pos_unreachable": (":14: pose 50",), "pos_overflow": (":14: pose 50",),
    "pos_negative": (":14: ",), "pos_huge_number": (":14: ",), "pos_latin1": (":4: ",),
}


def _argv(command, good, out, replace=None, plane_map=None):
    argv, slots, _ = COMMANDS[command]
    argv = list(argv)
    for slot in slots:
        argv += [f"--{slot}", (replace or {}).get(slot, good[slot])]
    if plane_map:
        argv += ["--planes", plane_map]
    return argv + ["--out", str(out)]


def _run_in_process(argv, capsys):
    status = cli.main(argv)
    captured = capsys.readouterr()
    return status, [line for line in captured.err.splitlines() if line.strip()]


def _assert_refused(status, err, named, out, before=None):
    assert status == 2, err
    assert len(err) == 1, err
    assert err[0].startswith("error: ") and named in err[0], err
    if before is None:
        assert not os.path.exists(out), f"{out} was written"
    else:
        assert open(out).read() == before, f"{out} was changed"


@pytest.mark.parametrize("command,slot,bad_name,plane_map", CASES,
                         ids=[f"{c}-{s}={b}" for c, s, b, _ in CASES])
def test_bad_input_is_refused_in_one_line_naming_the_file(files, tmp_path, capsys, command,
                                                         slot, bad_name, plane_map):
    good, bad, _ = files
    out = tmp_path / ("out" + COMMANDS[command][2])
    status, err = _run_in_process(_argv(command, good, out, {slot: bad[bad_name]}, plane_map),
                                  capsys)
    # A folder input is named by the file inside it that is wrong.
    named = bad[bad_name] if bad_name != "dmis_dup" else "pose_3.dmi"
    _assert_refused(status, err, named, out)
    if bad_name in LOCATIONS and (command, bad_name) != ("calibrate_seed", "mot_swapped"):
        assert err[0].startswith(tuple(f"error: {named}{w}" for w in LOCATIONS[bad_name])), err


@pytest.mark.parametrize("command", list(COMMANDS))
@pytest.mark.parametrize("where", ["no_folder", "under_a_file", "a_folder"])
def test_unwritable_out_is_bad_input(files, tmp_path, capsys, command, where):
    good, _, folder = files
    suffix = COMMANDS[command][2]
    out = {"no_folder": tmp_path / "no" / "such" / f"out{suffix}",
           "under_a_file": folder / "points.csv" / f"out{suffix}",
           "a_folder": tmp_path}[where]
    before = sorted(os.listdir(tmp_path))
    status, err = _run_in_process(_argv(command, good, out), capsys)
    assert status == 2, err
    assert len(err) == 1 and str(out) in err[0], err
    assert sorted(os.listdir(tmp_path)) == before  # no temporary file left behind


@pytest.mark.parametrize("command", ["frames", "calibrate_seed", "ik"])
def test_existing_out_is_left_unchanged(files, tmp_path, capsys, command):
    good, bad, _ = files
    out = tmp_path / ("out" + COMMANDS[command][2])
    out.write_text("the previous result\n")
    slot = {"frames": "points", "calibrate_seed": "motors", "ik": "poses"}[command]
    bad_name = {"frames": "pts_no_gamma", "calibrate_seed": "mot_swapped",
                "ik": "pos_unreachable"}[command]
    status, err = _run_in_process(_argv(command, good, out, {slot: bad[bad_name]}), capsys)
    _assert_refused(status, err, bad[bad_name], out, before="the previous result\n")


@pytest.mark.parametrize("plane_map", ["alpha=NOPE,beta=beta,gamma=gamma",
                                       "alpha=alpha,beta=alpha,gamma=gamma", "garbage"])
@pytest.mark.parametrize("command", ["planes", "frames", "calibrate_full"])
def test_plane_map_that_maps_to_nothing(files, tmp_path, capsys, command, plane_map):
    good, _, _ = files
    out = tmp_path / ("out" + COMMANDS[command][2])
    status, err = _run_in_process(_argv(command, good, out, plane_map=plane_map), capsys)
    assert status == 2 and len(err) == 1, err
    # A label that matches no plane names the points file; a malformed map the option.
    assert (good["points"] if "NOPE" in plane_map else "--planes") in err[0], err
    assert not out.exists()


@pytest.mark.parametrize("options", [["--noise-um", "nan"], ["--outlier-um", "inf"],
                                     ["--translation", "-1"], ["--seed", "-1"]])
def test_simulate_refuses_bad_options(tmp_path, capsys, options):
    out = tmp_path / "sim"
    status, err = _run_in_process(["simulate", "--out", str(out), "--poses", "2", *options],
                                  capsys)
    assert status == 2 and len(err) == 1 and options[0] in err[0], err
    assert not out.exists()


def test_simulate_out_under_a_file(files, capsys):
    _, _, folder = files
    out = folder / "points.csv" / "sim"
    status, err = _run_in_process(["simulate", "--out", str(out), "--poses", "2"], capsys)
    assert status == 2 and len(err) == 1 and str(out) in err[0], err


def test_simulate_checks_every_file_before_writing_any(tmp_path, capsys):
    """A folder where truth.json goes: points.csv, motors.csv... were written first."""
    (tmp_path / "truth.json").mkdir()
    status, err = _run_in_process(["simulate", "--out", str(tmp_path), "--poses", "2"], capsys)
    assert status == 2 and len(err) == 1, err
    assert err[0] == f"error: {tmp_path / 'truth.json'}: cannot write: it is a folder", err
    assert os.listdir(tmp_path) == ["truth.json"]


def _subprocess(*args):
    return subprocess.run([sys.executable, "-m", "ThreePlanesWorkbench", *map(str, args)],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)


def test_through_the_module_entry_point(files, tmp_path):
    """The real ``python3 -m ThreePlanesWorkbench``: an unwritable --out exits 2, one line."""
    good, _, _ = files
    out = tmp_path / "missing" / "poses.csv"
    run = _subprocess("frames", "--points", good["points"], "--out", out)
    assert run.returncode == 2, run.stderr
    assert run.stderr.strip().splitlines() == [
        f"error: {out}: cannot write: the folder does not exist"]


def test_warnings_are_printed_on_success_and_dropped_on_refusal(files, tmp_path):
    """fk outside the strokes warns; with a second, unclosable row it refuses in one line."""
    good, _, _ = files
    motors = tmp_path / "motors.csv"
    motors.write_text("pose,h1,h2,h3,h4,h5,h6\n0,0,0,0,0,0,0\n1,45,45,45,45,45,45\n")
    ok = _subprocess("fk", "--params", good["params"], "--motors", motors,
                     "--out", tmp_path / "ok.csv")
    assert ok.returncode == 0, ok.stderr
    warnings = ok.stderr.strip().splitlines()
    assert len(warnings) == 6 and all(w.startswith("warning: ") for w in warnings), ok.stderr
    motors.write_text(motors.read_text() + "2,300,-300,300,-300,300,-300\n")
    refused = _subprocess("fk", "--params", good["params"], "--motors", motors,
                          "--out", tmp_path / "refused.csv")
    assert refused.returncode == 2
    assert refused.stderr.strip().splitlines() == [refused.stderr.strip()]
    assert refused.stderr.startswith(f"error: {motors}:4: pose 2"), refused.stderr
    assert not (tmp_path / "refused.csv").exists()


def test_robot_move_refusal_is_one_line_even_after_warnings(files, tmp_path):
    """Parameters that warn (home closes to 5 um only), then a pose outside the strokes.

    In subprocesses: in one process Python would show each warning only once.
    """
    good, _, _ = files
    data = json.loads(open(good["nominal"]).read())
    for link in data["links"]:
        link["l"] += 0.005
    params = tmp_path / "loose.json"
    params.write_text(json.dumps(data))
    refused = _subprocess("robot", "move", "--dry-run", "--params", params,
                          "--pose", "0,0,100,0,0,0")
    assert refused.returncode == 2, refused.stderr
    assert len(refused.stderr.strip().splitlines()) == 1, refused.stderr
    assert refused.stderr.startswith("error: "), refused.stderr
    moved = _subprocess("robot", "move", "--dry-run", "--params", params,
                        "--pose", "0,0,1,0,0,0")
    assert moved.returncode == 0, moved.stderr
    assert moved.stderr.count(f"warning: {params}") == 6, moved.stderr


def test_out_to_a_pipe_is_written_into_not_replaced(files, tmp_path, capsys):
    """``--out /dev/stdout`` or a FIFO: renaming a temporary file over it would replace
    the device (as root, /dev/null itself); the table goes into the pipe instead."""
    import stat
    import threading
    good, _, _ = files
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    received = []
    reader = threading.Thread(target=lambda: received.append(open(fifo).read()), daemon=True)
    reader.start()
    status, err = _run_in_process(_argv("ik", good, fifo), capsys)
    reader.join(timeout=30)
    assert status == 0, err
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert received and received[0].splitlines()[0] == "pose,h1,h2,h3,h4,h5,h6"
    assert len(received[0].splitlines()) == POSES + 2


@pytest.mark.parametrize("method", ["full", "seed"])
def test_calibrate_refuses_motors_that_never_move(files, tmp_path, capsys, method):
    """Every pose at home (displacements of 1e-14 mm): the full method crashed on a
    singular matrix, the seed method blamed a track direction."""
    good, _, _ = files
    motors = tmp_path / "still.csv"
    rows = ["pose,h1,h2,h3,h4,h5,h6", "0,0,0,0,0,0,0"]
    rows += [f"{k},1e-14,0,0,0,0,0" for k in range(1, POSES + 1)]
    motors.write_text("\n".join(rows) + "\n")
    out = tmp_path / "r.json"
    status, err = _run_in_process(["calibrate", "--method", method, "--points", good["points"],
                                   "--motors", str(motors), "--nominal", good["nominal"],
                                   "--out", str(out)], capsys)
    _assert_refused(status, err, str(motors), out)
    assert "no measured pose moves the motors" in err[0]


# -- commands that make a folder or several outputs: check them all before writing any --

@pytest.mark.parametrize("options", [["--poses", "0"], ["--verify", "0"], ["--noise-um", "-1"],
                                     ["--noise-um", "nan"], ["--seed", "-1"],
                                     ["--method", "seed", "--poses", "8"]],
                         ids=lambda o: "".join(o))
def test_demo_refuses_bad_options_before_making_anything(tmp_path, capsys, options):
    """They gave ValueError tracebacks after the folder was made."""
    out = tmp_path / "demo"
    status, err = _run_in_process(["demo", "--out", str(out), *options], capsys)
    option = options[-2]
    assert status == 2 and len(err) == 1 and err[0].startswith(f"error: {option} "), err
    assert not out.exists()


@pytest.mark.parametrize("where", ["a_file", "under_a_file", "a_folder_in_the_way"])
def test_demo_refuses_an_out_it_cannot_use_before_making_anything(files, tmp_path, capsys,
                                                                  where):
    """FileExistsError / NotADirectoryError tracebacks; a folder where report.html goes
    would have failed after the plots were written."""
    _, _, folder = files
    if where == "a_folder_in_the_way":
        out = tmp_path / "demo"
        (out / "report.html").mkdir(parents=True)
        named = out / "report.html"
    else:
        out = folder / "points.csv" / ("d" if where == "under_a_file" else "")
        named = str(out).rstrip("/")
    before = open(folder / "points.csv").read()
    listing = sorted(os.listdir(tmp_path))
    status, err = _run_in_process(["demo", "--out", str(out), "--poses", "4"], capsys)
    assert status == 2 and len(err) == 1 and err[0].startswith(f"error: {named}: "), err
    assert open(folder / "points.csv").read() == before
    assert sorted(os.listdir(tmp_path)) == listing
    if where == "a_folder_in_the_way":
        assert os.listdir(out) == ["report.html"]


@pytest.mark.parametrize("refused", ["--uncertainty", "--out"])
def test_frames_refused_output_leaves_no_other_one(files, tmp_path, capsys, refused):
    """--uncertainty into a missing folder exited 2 but left --out written."""
    good, _, _ = files
    paths = {"--out": tmp_path / "f.csv", "--uncertainty": tmp_path / "u.csv"}
    paths[refused] = tmp_path / "no" / paths[refused].name
    status, err = _run_in_process(["frames", "--points", good["points"],
                                   *[str(a) for kv in paths.items() for a in kv]], capsys)
    assert status == 2 and len(err) == 1, err
    assert err[0] == f"error: {paths[refused]}: cannot write: the folder does not exist", err
    assert os.listdir(tmp_path) == []


def _session_run(good, journal, *extra, poses=None):
    return ["robot", "session", "run", "--port", SIMULATOR, "--params", good["nominal"],
            "--poses", poses or good["poses"], "--cmm", "twin:1", "--journal", str(journal),
            *map(str, extra)]


@pytest.mark.parametrize("where", ["journal", "export", "log"])
def test_session_run_refuses_an_unwritable_output_before_it_starts(files, tmp_path, capsys,
                                                                   where):
    """A journal in a missing folder gave a traceback; an --export under a file one after
    the whole session had run."""
    good, _, folder = files
    journal, extra = tmp_path / "j.jsonl", []
    if where == "journal":
        journal = named = tmp_path / "no" / "j.jsonl"
    elif where == "export":
        named = folder / "points.csv" / "e"
        extra = ["--export", named]
    else:
        named = tmp_path / "no" / "traffic.log"
        extra = ["--log", named]
    status, err = _run_in_process(_session_run(good, journal, *extra), capsys)
    assert status == 2 and len(err) == 1 and err[0].startswith(f"error: {named}: "), err
    assert os.listdir(tmp_path) == []  # no journal, no traffic log


def test_session_run_names_the_poses_file_and_line_of_an_unreachable_pose(files, tmp_path,
                                                                          capsys):
    good, bad, _ = files
    status, err = _run_in_process(_session_run(good, tmp_path / "j.jsonl",
                                               poses=bad["pos_unreachable"]), capsys)
    assert status == 2 and len(err) == 1, err
    assert err[0].startswith(f"error: {bad['pos_unreachable']}:14: pose 50 "), err
    assert "unreachable" in err[0] and os.listdir(tmp_path) == []


@pytest.mark.parametrize("where", ["under_a_file", "nothing_recorded"])
def test_session_export_refusal_makes_no_folder(files, tmp_path, capsys, where):
    """--out under a file gave a traceback; a journal with nothing to export left the
    folder made."""
    from ThreePlanesWorkbench.motion.safety import MotionLimits
    from ThreePlanesWorkbench.motion.journal import Journal
    from ThreePlanesWorkbench.motion.session_plan import plan_session
    good, _, folder = files
    nominal = read_parameters(good["nominal"])
    journal = tmp_path / "j.jsonl"
    Journal.create(str(journal), plan_session(nominal, [0], [[0.0] * 6],
                                              MotionLimits.for_params(nominal)))
    out = folder / "points.csv" / "e" if where == "under_a_file" else tmp_path / "e" / "f"
    status, err = _run_in_process(["robot", "session", "export", "--journal", str(journal),
                                   "--out", str(out)], capsys)
    named = out if where == "under_a_file" else journal
    assert status == 2 and len(err) == 1 and err[0].startswith(f"error: {named}: "), err
    assert os.listdir(tmp_path) == ["j.jsonl"]
