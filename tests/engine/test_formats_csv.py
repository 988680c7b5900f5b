"""CSV and plain ASCII probe points: the SPEC's CSV, plain exports, encodings, units,
errors and warnings."""

import os
import warnings

import numpy as np
import pytest

from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.csv_points import read_points_csv, write_points_csv
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "formats")

# Three points of a plane z = 5 with outward normal +z, used by the small files below.
TRIANGLE = np.array([[0.0, 0.0, 5.0], [10.0, 0.0, 5.0], [0.0, 10.0, 5.0]])


def write(tmp_path, name, text, encoding="utf-8", newline="\n"):
    path = tmp_path / name
    path.write_bytes(text.replace("\n", newline).encode(encoding))
    return str(path)


def read_quietly(path, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("error", ThreePlanesWarning)
        return read_points_csv(path, **options)


def only_plane(measurements):
    assert len(measurements.planes) == 1
    return measurements.planes[0]


def test_spec_csv_with_header_in_any_order_and_extra_columns():
    m = read_quietly(os.path.join(DATA, "corner_spec.csv"))
    assert [(p.pose, p.label.lower()) for p in m.planes] == [
        (0, "alpha"), (0, "beta"), (0, "gamma"), (1, "alpha"), (1, "beta"), (1, "gamma")]
    alpha0 = m.planes[0]
    assert alpha0.label == "alpha"  # the first spelling of the group
    np.testing.assert_array_equal(alpha0.xyz, [[82.5, 33.0, 30.0], [97.0, 35.5, 30.0],
                                               [95.5, 48.0, 30.0]])
    np.testing.assert_array_equal(alpha0.ijk, [[0, 0, 1]] * 3)
    assert alpha0.lines == [3, 4, 5]
    assert m.planes[1].lines == [6, 7, 8]  # a quoted comma in an ignored column


def test_round_trip_through_the_writer(tmp_path):
    rng = np.random.default_rng(5)
    original = Measurements()
    for pose in (0, 3):
        for label in ("alpha", "PLN_B"):
            xyz = rng.uniform(-500, 500, (4, 3))
            ijk = rng.normal(size=(4, 3))
            ijk /= np.linalg.norm(ijk, axis=1)[:, None]
            # a plane's points with arbitrary vectors would warn; keep the points on a plane
            n = ijk[0]
            xyz -= np.outer((xyz - xyz[0]) @ n, n)
            original.add(PlanePoints(pose, label, xyz, np.tile(n, (4, 1))))
    path = str(tmp_path / "points.csv")
    write_points_csv(path, original)
    again = read_quietly(path)
    assert [(p.pose, p.label) for p in again.planes] == [(p.pose, p.label)
                                                          for p in original.planes]
    for a, b in zip(original.planes, again.planes):
        np.testing.assert_array_equal(a.xyz, b.xyz)  # repr() floats round-trip exactly
        np.testing.assert_allclose(a.ijk, b.ijk, rtol=0, atol=1e-15)


def test_writer_refuses_what_the_csv_cannot_hold(tmp_path):
    fitted_only = Measurements([PlanePoints(0, "alpha", np.zeros((0, 3)),
                                            fitted=(np.zeros(3), np.array([0, 0, 1.0])))])
    centres = Measurements([PlanePoints(0, "alpha", TRIANGLE, compensated=False,
                                        probe_radius=1.0)])
    for m in (fitted_only, centres):
        with pytest.raises(InputError):
            write_points_csv(str(tmp_path / "out.csv"), m)
        assert not (tmp_path / "out.csv").exists()


@pytest.mark.parametrize("name, text", [
    ("comma_3.csv", "x,y,z\n0,0,5\n10,0,5\n0,10,5\n"),
    ("semicolon_3.csv", "X;Y;Z;\n0;0;5;\n10;0;5;\n0;10;5;\n"),  # trailing separators
    ("tab_3.txt", "# exported\nZ\tX\tY\n5\t0\t0\n5\t10\t0\n5\t0\t10\n"),
    ("space_3.txt", "  X   Y   Z\n 0.0 0.0 5.0\n 1e1 0 +5\n 0 10.0 5.\n"),
    ("decimal_comma_3.csv", "x;y;z\n0,0;0;5,0\n10,0;0;5\n0;10;5,00\n"),
    ("decimal_comma_spaces_3.txt", "0,0 0,0 5,0\n10,0 0 5\n0 10 5,00\n"),
    ("aliases_3.csv", "Meas X [mm],meas_y [mm],Z_actual(mm),nominal z\n0,0,5,9\n10,0,5,9\n"
                      "0,10,5,9\n"),
    ("plain_3.xyz", "0 0 5\n10 0 5\n0 10 5\n"),
    ("comments_3.asc", "// header comment\n! another\n% and another\n$$ DMIS-like\n\n"
                       "0 0 5\n10 0 5\n0 10 5\n"),
])
def test_plain_exports_give_one_plane_of_the_pose_in_the_name(tmp_path, name, text):
    plane = only_plane(read_quietly(write(tmp_path, name, text)))
    assert plane.pose == 3
    assert plane.label == name.split("_3")[0]
    np.testing.assert_allclose(plane.xyz, TRIANGLE, rtol=0, atol=1e-12)
    assert plane.ijk is None


@pytest.mark.parametrize("encoding, newline", [
    ("utf-8-sig", "\r\n"), ("utf-8", "\r"), ("utf-16", "\r\n"), ("cp1252", "\n")])
def test_byte_order_marks_encodings_and_line_endings(tmp_path, encoding, newline):
    text = ("XYZIJK METRIC\n# Messung \u00b0 \u00b5m\nPLN_A\n0 0 5 0 0 1\n10 0 5 0 0 1\n"
            "0 10 5 0 0 1\n\nPLN_B\n0 0 0 1 0 0\n0 3 0 1 0 0\n0 0 3 1 0 0\n")
    m = read_quietly(write(tmp_path, "run_12.txt", text, encoding, newline))
    a, b = m.planes
    assert (a.pose, a.label, b.pose, b.label) == (12, "PLN_A", 12, "PLN_B")
    np.testing.assert_array_equal(a.xyz, TRIANGLE)
    np.testing.assert_array_equal(b.ijk, [[1, 0, 0]] * 3)
    assert a.lines == [4, 5, 6] and b.lines == [9, 10, 11]  # editor line numbers


@pytest.mark.parametrize("text, options", [
    ("XYZ INCH\n0 0 5\n10 0 5\n0 10 5\n", {}),
    ("units: inch\nx,y,z\n0,0,5\n10,0,5\n0,10,5\n", {}),
    ("# Units = INCH\nx,y,z\n0,0,5\n10,0,5\n0,10,5\n", {}),
    ("UNITS/INCH\n0 0 5\n10 0 5\n0 10 5\n", {}),
    ("x [in],y [in],z [in]\n0,0,5\n10,0,5\n0,10,5\n", {}),
    ("x,y,z\n0,0,5\n10,0,5\n0,10,5\n", {"units": "inch"}),
    ("units,inch\nx,y,z\n0,0,5\n10,0,5\n0,10,5\n", {"units": "INCH"}),
])
def test_inch_converts_to_mm(tmp_path, text, options):
    plane = only_plane(read_quietly(write(tmp_path, "alpha_0.csv", text), **options))
    np.testing.assert_allclose(plane.xyz, TRIANGLE * 25.4, rtol=1e-15)


def test_explicit_mm_and_user_mm_agree(tmp_path):
    plane = only_plane(read_quietly(write(tmp_path, "alpha_0.csv", "XYZ MM\n0 0 5\n10 0 5\n"
                                          "0 10 5\n"), units="mm"))
    np.testing.assert_array_equal(plane.xyz, TRIANGLE)


def test_pose_given_by_the_user_and_label_from_the_whole_name(tmp_path):
    plane = only_plane(read_quietly(write(tmp_path, "PLN7.txt", "0 0 5\n10 0 5\n0 10 5\n"),
                                    pose=2))
    assert (plane.pose, plane.label) == (2, "PLN7")


@pytest.mark.parametrize("name, text, options, line, words", [
    ("a_0.csv", "x,y,z\n0,0,5\n1O,0,5\n0,10,5\n", {}, 3, "x = '1O' is not a number"),
    ("a_0.csv", "x,y,z\n0,0,5\n10,0,nan\n0,10,5\n", {}, 3, "z = 'nan' is not a number"),
    ("a_0.csv", "x,y,z\n0,0,5\n10,0,1e999\n0,10,5\n", {}, 3, "out of range"),
    ("a_0.csv", "x,y,z\n0,0,5\n10,0,5\n", {}, 2, "2 points: fewer than three"),
    ("a_0.csv", "x,y,z\n0,0,5\n1,1,5\n2,2,5\n", {}, 2, "lie on a line"),
    ("a_0.csv", "x,y,z\n0,0,5\n0,0,5\n0,0,5\n", {}, 2, "lie on a line"),
    ("a_0.csv", "x,y\n0,0\n", {}, 1, "no column 'z'"),
    ("a_0.csv", "x,y,z,i,j\n0,0,5,0,0\n", {}, 1, "not all of i, j, k"),
    ("a_0.csv", "x,X,y,z\n0,0,0,5\n", {}, 1, "two columns for x"),
    ("a_0.csv", "x,y,z\n0,0,5\n10,0\n0,10,5\n", {}, 3, "2 fields, the header needs 3"),
    ("p.csv", "pose,plane,x,y,z\nA,alpha,0,0,5\n", {}, 2, "pose 'A' is not a whole number"),
    ("p.csv", "pose,plane,x,y,z\n-1,alpha,0,0,5\n", {}, 2, "pose '-1' is not a whole number"),
    ("p.csv", "pose,plane,x,y,z\n0,,0,0,5\n", {}, 2, "empty plane label"),
    ("p.csv", "pose,plane,x,y,z\n0,a,0,0,5\n", {"pose": 3}, 1, "has a pose column"),
    ("a_0.txt", "0 0 5\n10 0 5 0 0 1\n0 10 5\n", {}, 2, "6 fields"),
    ("a_0.txt", "0 0 5 1\n", {}, 1, "4 fields: a file without a header has 3"),
    ("a_0.txt", "XYZIJK\n0 0 5\n", {}, 2, "3 fields"),
    ("a_0.txt", "0 0 5\nPLN_B\n0 0 0\n0 1 0\n1 0 0\n", {}, 1, "before the first feature"),
    ("a_0.txt", "units: furlong\n0 0 5\n", {}, 1, "unknown unit 'furlong'"),
    ("a_0.txt", "x [deg],y,z\n0 0 5\n", {}, 1, "unknown unit 'deg'"),
    ("a_0.txt", "units: mm\nXYZ\n", {}, None, "no points"),
    ("a_0.txt", "units: mm\nunits: inch\n0 0 5\n", {}, 2, "contradict those of line 1"),
    ("a_0.txt", "units: inch\n0 0 5\n10 0 5\n0 10 5\n", {"units": "mm"}, 1,
     "declares inch but the units option says mm"),
    ("a_0.txt", "0 0 5\n10 0 5\n0 10 5\n", {"units": "cubit"}, None, "unknown unit 'cubit'"),
    ("noname.txt", "0 0 5\n10 0 5\n0 10 5\n", {}, None, "no pose number in the file name"),
    ("a_0.txt", "\n\n# only comments\n", {}, None, "no points"),
    ("a_0.txt", "0 0 5e7\n10 0 5\n0 10 5\n", {"units": "inch"}, 1, "beyond"),
])
def test_rejections_name_file_line_and_what(tmp_path, name, text, options, line, words):
    path = write(tmp_path, name, text)
    with pytest.raises(InputError) as caught:
        read_points_csv(path, **options)
    error = caught.value
    assert words in error.message
    if "cubit" in words:
        assert error.element == "units option"  # the option is wrong, not the file
    else:
        assert error.file == path
    assert error.line == line


def test_a_binary_file_is_rejected(tmp_path):
    path = tmp_path / "a_0.csv"
    path.write_bytes(b"x,y,z\n\x00\x01\x02")
    with pytest.raises(InputError, match="binary") as caught:
        read_points_csv(str(path))
    assert caught.value.line == 2


def test_a_missing_file_is_rejected(tmp_path):
    with pytest.raises(InputError, match="cannot read"):
        read_points_csv(str(tmp_path / "none_1.csv"))


def test_warnings_for_non_unit_and_disagreeing_probe_vectors(tmp_path):
    text = ("pose,plane,x,y,z,i,j,k\n0,a,0,0,5,0,0,1\n0,a,10,0,5,0,0,1.05\n"
            "0,a,0,10,5,0.2,0,1\n0,a,10,10,5,0,0,1\n")
    with pytest.warns(ThreePlanesWarning) as record:
        plane = only_plane(read_points_csv(write(tmp_path, "p.csv", text)))
    messages = [str(w.message) for w in record]
    # the line named is the worst vector's (length 1.05 on line 3)
    assert any("2 of 4 probe vectors of plane a are not unit vectors" in m and ":3:" in m
               for m in messages), messages
    assert any("1 of 4 probe vectors of plane a differ from the normal of its points by more "
               "than 5 deg (worst 11.3 deg)" in m and ":4:" in m for m in messages), messages
    np.testing.assert_allclose(np.linalg.norm(plane.ijk, axis=1), 1.0)


def test_small_tilts_do_not_warn(tmp_path):
    # 2 degrees of hand-guided approach and 4-decimal vectors: normal, no warning.
    t = np.radians(2.0)
    text = ("x,y,z,i,j,k\n0,0,5,0,0,1\n10,0,5,%.4f,0,%.4f\n0,10,5,0,0,1\n"
            % (np.sin(t), np.cos(t)))
    read_quietly(write(tmp_path, "a_0.csv", text))


def test_all_zero_probe_vectors_mean_no_vectors(tmp_path):
    with pytest.warns(ThreePlanesWarning, match="all zero: ignored"):
        plane = only_plane(read_points_csv(write(tmp_path, "a_0.txt", "0 0 5 0 0 0\n"
                                                 "10 0 5 0 0 0\n0 10 5 0 0 0\n")))
    assert plane.ijk is None


def test_one_zero_probe_vector_is_an_error(tmp_path):
    with pytest.raises(InputError, match="zero vector") as caught:
        read_points_csv(write(tmp_path, "a_0.txt", "0 0 5 0 0 1\n10 0 5 0 0 0\n"
                                                   "0 10 5 0 0 1\n"))
    assert caught.value.line == 2


@pytest.mark.parametrize("name, text, lines", [
    # SPEC 2 sets no row order: plane a's fourth point after plane b's rows
    ("p.csv", "pose,plane,x,y,z\n0,a,0,0,5\n0,a,10,0,5\n0,a,0,10,5\n0,b,0,0,6\n0,b,1,0,6\n"
              "0,b,0,1,6\n0,a,10,10,5\n", {"a": [2, 3, 4, 8], "b": [5, 6, 7]}),
    # the same label in two sections of a plain export
    ("a_0.txt", "PLN_A\n0 0 5\n10 0 5\n0 10 5\nPLN_B\n0 0 6\n1 0 6\n0 1 6\nPLN_A\n1 1 5\n",
     {"PLN_A": [2, 3, 4, 10], "PLN_B": [6, 7, 8]}),
])
def test_a_plane_given_in_several_blocks_is_one_plane(tmp_path, name, text, lines):
    m = read_quietly(write(tmp_path, name, text))
    assert {p.label: p.lines for p in m.planes} == lines
    a = next(p for p in m.planes if p.label.lower().endswith("a"))
    np.testing.assert_array_equal(a.xyz[-1], [10, 10, 5] if name == "p.csv" else [1, 1, 5])


def test_shuffled_rows_read_as_the_sorted_file(tmp_path):
    rows = [f"{pose},{label},{x},{y},{z + pose}" for pose in (0, 1) for label, z in
            (("alpha", 5), ("beta", 6), ("gamma", 7)) for x, y in ((0, 0), (10, 0), (0, 10),
                                                                   (7, 3))]
    order = np.random.default_rng(3).permutation(len(rows))
    sorted_m = read_quietly(write(tmp_path, "s.csv", "pose,plane,x,y,z\n" + "\n".join(rows)))
    shuffled = read_quietly(write(tmp_path, "r.csv", "pose,plane,x,y,z\n"
                                  + "\n".join(rows[k] for k in order)))
    by_key = {(p.pose, p.label): p for p in shuffled.planes}
    assert sorted(by_key) == sorted((p.pose, p.label) for p in sorted_m.planes)
    for p in sorted_m.planes:
        q = by_key[(p.pose, p.label)]
        # each point keeps its own line: line n of r.csv holds row order[n - 2] of s.csv
        rows_of_q = [int(order[n - 2]) for n in q.lines]
        assert sorted(rows_of_q) == [n - 2 for n in p.lines]
        np.testing.assert_array_equal(q.xyz, [p.xyz[p.lines.index(r + 2)] for r in rows_of_q])


def caught_warnings(path):
    """``(measurements, [warning texts])`` of a read that must not fail."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = read_points_csv(path)
    return m, [str(w.message) for w in caught if issubclass(w.category, ThreePlanesWarning)]


def test_a_plane_measured_again_with_the_same_pose_number_is_warned_of(tmp_path):
    """The reviewer's case: pose 0's 12 rows, then the same rows with x + 0.5 (a plane
    measured again, pasted with pose number 0): still read (rows may come in any order),
    as one plane of 8 points per plane, but each plane warns with its pose, plane and lines."""
    first = [f"0,{label},{x},{y},{z}" for label, z in (("alpha", 5), ("beta", 6), ("gamma", 7))
             for x, y in ((0, 0), (10, 0), (0, 10), (7, 3))]
    again = [f"0,{label},{float(x) + 0.5},{y},{z}" for label, x, y, z in
             (r.split(",")[1:] for r in first)]
    path = write(tmp_path, "p.csv", "pose,plane,x,y,z\n" + "\n".join(first + again) + "\n")
    m, texts = caught_warnings(path)
    assert [(p.pose, p.label, len(p.xyz)) for p in m.planes] == [
        (0, "alpha", 8), (0, "beta", 8), (0, "gamma", 8)]
    # line 1 the header, lines 2-13 the first block, 14-25 the second
    # All three planes are z = const, so x + 0.5 keeps each block on the other's plane.
    assert texts == [f"{path}:{14 + 4 * k}: pose 0, plane {label} is given in 2 separate "
                     f"blocks (lines {2 + 4 * k}-{5 + 4 * k} and {14 + 4 * k}-{17 + 4 * k}), "
                     f"each a whole plane of 3 or more points: they are read as one plane of "
                     f"8 points (a plane measured again, pasted with the same pose number?); "
                     f"the blocks agree (lines {14 + 4 * k}-{17 + 4 * k} lie 0 mm RMS off the "
                     f"plane of lines {2 + 4 * k}-{5 + 4 * k})"
                     for k, label in enumerate(("alpha", "beta", "gamma"))]


def test_a_feature_label_given_twice_in_a_plain_export_is_warned_of(tmp_path):
    # PLN_A's section again after PLN_B's, and then right after itself: three blocks
    path = write(tmp_path, "run_3.txt", "PLN_A\n0 0 5\n10 0 5\n0 10 5\nPLN_B\n0 0 6\n"
                                        "1 0 6\n0 1 6\nPLN_A\n1 1 5\n9 1 5\n1 9 5\n"
                                        "PLN_A\n2 2 5\n8 2 5\n2 8 5\n")
    m, texts = caught_warnings(path)
    assert {p.label: len(p.xyz) for p in m.planes} == {"PLN_A": 9, "PLN_B": 3}
    assert len(texts) == 1
    assert texts[0].startswith(f"{path}:10: pose 3, plane PLN_A is given in 3 separate blocks "
                               "(lines 2-4, 10-12 and 14-16)"), texts


def test_a_shuffled_file_of_many_points_per_plane_does_not_warn(tmp_path):
    """Shuffled rows start every plane again many times; none is a whole block twice.

    One pose, 3 planes of 8 points: the case where a shuffle gives two whole blocks
    most often (0.15 % of shuffles, see csv_points.MIN_BLOCK_POINTS); the seed is one of the rest.
    """
    rows = [f"0,{label},{x},{y},{z}" for label, z in (("alpha", 5), ("beta", 6), ("gamma", 7))
            for x, y in ((0, 0), (10, 0), (0, 10), (7, 3), (3, 7), (9, 9), (5, 1), (1, 5))]
    order = np.random.default_rng(11).permutation(len(rows))
    path = write(tmp_path, "r.csv", "pose,plane,x,y,z\n" + "\n".join(rows[k] for k in order))
    m, texts = caught_warnings(path)
    assert texts == []
    assert [len(p.xyz) for p in m.planes] == [8, 8, 8]
    # every plane does start again after other rows (what the warning must not take for
    # a plane given twice), in blocks of which some have 2 or more points
    for p in m.planes:
        gaps = np.diff(p.lines)
        assert np.any(gaps > 1), p.lines
    assert any(np.any(np.diff(p.lines) == 1) for p in m.planes)


def test_planes_may_come_in_any_order_when_each_is_contiguous(tmp_path):
    """Plane by plane over all poses (pose 1's alpha after pose 0's gamma) is fine."""
    rows = [f"{pose},{label},{x},{y},{z}" for label, z in (("a", 5), ("b", 6))
            for pose in (1, 0) for x, y in ((0, 0), (10, 0), (0, 10))]
    m = read_quietly(write(tmp_path, "p.csv", "pose,plane,x,y,z\n" + "\n".join(rows) + "\n"))
    assert [(p.pose, p.label) for p in m.planes] == [(1, "a"), (0, "a"), (1, "b"), (0, "b")]
    assert all(len(p.xyz) == 3 for p in m.planes)


def test_zero_probe_vector_message_reads_as_english(tmp_path):
    with pytest.raises(InputError) as caught:
        read_points_csv(write(tmp_path, "alpha_0.txt", "0 0 5 0 0 1\n10 0 5 0 0 0\n"
                                                       "0 10 5 0 0 1\n"))
    assert caught.value.message == "one of the probe vectors of plane alpha is a zero vector"


# -- motors and poses tables: the points CSV's separators and decimal comma ------------

MOTORS_TEXT = "pose,h1,h2,h3,h4,h5,h6\n0,0,0,0,0,0,0\n1,1.5,-2.25,3,4,5,6.125\n"


@pytest.mark.parametrize("style", ["semicolon", "tab", "spaces", "spaces_decimal_comma"])
def test_motors_table_reads_in_every_separator_style(tmp_path, style):
    from ThreePlanesWorkbench.formats.tables import read_motors
    text = {"semicolon": MOTORS_TEXT.replace(",", ";").replace(".", ","),
            "tab": MOTORS_TEXT.replace(",", "\t"),
            "spaces": MOTORS_TEXT.replace(",", "  "),
            "spaces_decimal_comma": MOTORS_TEXT.replace(",", " ").replace(".", ",")}[style]
    expected = read_motors(write(tmp_path, "comma.csv", MOTORS_TEXT))
    path = write(tmp_path, "m.csv", "# exported by a spreadsheet\n" + text)
    table = read_motors(path)
    poses, h = table
    np.testing.assert_array_equal(poses, expected[0])
    np.testing.assert_array_equal(h, expected[1])
    # The table keeps each row's line, for messages about a row found bad later.
    assert (table.source, table.lines[1]) == (path, 4)


def test_poses_table_with_semicolons_names_a_bad_value_by_line(tmp_path):
    from ThreePlanesWorkbench.formats.tables import read_poses
    path = write(tmp_path, "p.csv", "pose;x;y;z;phi;theta;psi\n0;0;0;0;0;0;0\n"
                                    "1;1,5;2;3;0,5;abc;0\n")
    with pytest.raises(InputError, match="theta = 'abc' is not a number") as caught:
        read_poses(path)
    assert caught.value.line == 3


def test_a_comma_separated_table_has_no_decimal_comma(tmp_path):
    """In the comma style a comma separates: '1,5' is two fields, not 1.5."""
    from ThreePlanesWorkbench.formats.tables import read_motors
    poses, h = read_motors(write(tmp_path, "m.csv", "pose,h1,h2,h3,h4,h5,h6\n"
                                                    "1,1,5,2,3,4,5\n"))
    np.testing.assert_array_equal(h, [[1, 5, 2, 3, 4, 5]])


# -- the project's own tables are not probe points -------------------------------------

@pytest.mark.parametrize("text, kind, words", [
    ("pose,plane,x,y,z,i,j,k,points,flatness,rms\n0,alpha,0,0,5,0,0,1,4,0.001,0.0004\n",
     "planes", "this is a planes table"),
    ("pose;x;y;z;phi;theta;psi\n0;0;0;0;0;0;0\n1;1;2;3;0,5;0;0\n", "poses",
     "this is a poses table"),
    ("# motors\npose,h1,h2,h3,h4,h5,h6\n0,0,0,0,0,0,0\n", "motors",
     "this is a motor displacements table"),
])
def test_a_project_table_given_as_points_says_what_it_is(tmp_path, text, kind, words):
    from ThreePlanesWorkbench.formats.csv_points import file_table_kind
    path = write(tmp_path, "t.csv", text)
    with pytest.raises(InputError) as caught:
        read_points_csv(path)
    assert caught.value.message.startswith(words)
    assert "not probe points" in caught.value.message
    assert caught.value.line == text.count("\n", 0, text.index("pose")) + 1  # the header
    assert file_table_kind(path) == kind


def test_a_title_line_before_a_project_table_s_header_is_passed_over(tmp_path):
    """The header is found as the points reader finds it (the first line of more than
    one field), so a titled planes table in a folder is skipped, not read as points."""
    from ThreePlanesWorkbench.formats.csv_points import file_table_kind
    from ThreePlanesWorkbench.formats.load import read_points
    folder = tmp_path / "campaign"
    folder.mkdir()
    table = write(folder, "planes.csv", "Planes\npose,plane,x,y,z,i,j,k,points,flatness,rms\n"
                                        "0,alpha,0,0,5,0,0,1,3,0.001,0.0004\n")
    assert file_table_kind(table) == "planes"
    points = "pose,plane,x,y,z\n" + "".join(f"0,{label},{x},{y},{z}\n" for label, z in
                                              (("alpha", 5), ("beta", 6), ("gamma", 7))
                                              for x, y in ((0, 0), (10, 0), (0, 10)))
    write(folder, "points.csv", points)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = read_points(str(folder))
    assert sorted(p.label for p in m.planes) == ["alpha", "beta", "gamma"]
    assert [str(w.message) for w in caught] == [
        f"{folder}: skipped a table that is not probe points: planes.csv (fitted planes)"]


def test_a_points_csv_with_more_columns_is_no_project_table(tmp_path):
    from ThreePlanesWorkbench.formats.csv_points import file_table_kind
    path = write(tmp_path, "p.csv", "pose,plane,x,y,z,i,j,k,deviation\n0,a,0,0,5,0,0,1,0\n")
    assert file_table_kind(path) is None
    assert file_table_kind(str(tmp_path / "missing.csv")) is None
