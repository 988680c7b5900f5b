"""DMIS import: the real NIST samples, a hand-written three-plane output, errors, warnings."""

import os
import warnings

import numpy as np
import pytest

from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.dmis import parse_dmis, read_dmis

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
EXTERNAL = os.path.join(ROOT, "..", "shared", "external", "dmis")
DATA = os.path.join(HERE, "data", "formats")
INCH = 25.4


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_nist_program_meas_block_with_gotos_between_points():
    dmis = parse_dmis(os.path.join(EXTERNAL, "simple_in.dms"))
    kind, line, points = dmis.measured["A_CIRCLE"]
    assert (kind, line) == ("CIRCLE", 23)
    assert [p[0] for p in points] == [25, 26, 27, 28]
    np.testing.assert_array_equal([p[1] for p in points],
                                  [[75, 50, 40], [25, 50, 40], [50, 75, 40], [50, 25, 40]])
    np.testing.assert_array_equal([p[2] for p in points],
                                  [[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0]])
    assert dmis.nominal["A_CIRCLE"][0] == "CIRCLE"


def test_nist_output_continuation_line_is_joined():
    dmis = parse_dmis(os.path.join(EXTERNAL, "output.dms"))
    kind, line, args = dmis.actual["A_CIRCLE"]
    assert (kind, line) == ("CIRCLE", 5)
    assert args == ("INNER", "CART", "50.00000", "50.00000", "40.00000", "0.00000",
                    "0.00000", "1.00000", "50.00000")


@pytest.mark.parametrize("name", ["simple_in.dms", "output.dms"])
def test_nist_samples_hold_no_plane_and_say_what_they_hold(name):
    path = os.path.join(EXTERNAL, name)
    with pytest.raises(InputError) as caught:
        read_dmis(path)
    assert caught.value.file == path
    assert "no measured plane in the file (found: A_CIRCLE (a CIRCLE feature))" in str(
        caught.value)


def test_three_planes_measured_fitted_and_constructed_in_inch():
    path = os.path.join(DATA, "corner_pose_4.dmo")
    with warnings.catch_warnings():
        warnings.simplefilter("error", ThreePlanesWarning)
        m = read_dmis(path)
    planes = {p.label: p for p in m.planes}
    assert sorted(planes) == ["PLN_FRONT", "PLN_SIDE", "PLN_TOP"]
    assert {p.pose for p in m.planes} == {4}
    top, side, front = planes["PLN_TOP"], planes["PLN_SIDE"], planes["PLN_FRONT"]
    np.testing.assert_allclose(top.xyz, INCH * np.array(
        [[3.3, 1.3, 1.2], [3.9, 1.35, 1.2], [3.8, 1.9, 1.2], [3.35, 1.85, 1.2]]), rtol=1e-15)
    assert top.lines == [11, 12, 14, 17]  # the continued PTMEAS counts at its first line
    np.testing.assert_array_equal(top.ijk, [[0, 0, 1]] * 4)
    np.testing.assert_allclose(top.fitted[0], INCH * np.array([3.5875, 1.6, 1.2]))
    np.testing.assert_allclose(top.nominal[0], INCH * np.array([3.6, 1.6, 1.2]))
    assert len(side.xyz) == 0 and side.nominal is None
    np.testing.assert_allclose(side.fitted[0], INCH * np.array([4.0, 1.6, 0.8]))
    np.testing.assert_array_equal(side.fitted[1], [1, 0, 0])
    np.testing.assert_allclose(front.xyz, INCH * np.array(
        [[3.3, 2.0, 0.5], [3.9, 2.0, 0.55], [3.6, 2.0, 1.1]]), rtol=1e-15)
    np.testing.assert_array_equal(front.ijk, [[0, 1, 0]] * 3)
    assert front.lines == [22, 23, 24]  # the point features' lines
    kinds = {o.label: o.kind for o in m.others}
    assert kinds["HOLE"] == "a CIRCLE feature" and kinds["F1"] == "a POINT feature"


def test_pose_option_overrides_the_file_name():
    m = read_dmis(os.path.join(DATA, "corner_pose_4.dmo"), pose=11)
    assert {p.pose for p in m.planes} == {11}


PLANE_BLOCK = ("MEAS/PLANE,F(A),3\nPTMEAS/CART,0,0,5,0,0,1\nPTMEAS/CART,10,0,5,0,0,1\n"
               "PTMEAS/CART,0,10,5,0,0,1\nENDMES\n")


@pytest.mark.parametrize("text, options, line, words", [
    ("UNITS/FURLONG,ANGDEC\n" + PLANE_BLOCK, {}, 1, "unknown unit 'FURLONG'"),
    ("UNITS/INCH\n" + PLANE_BLOCK, {"units": "mm"}, 1, "declares inch but the units option"),
    ("PTMEAS/CART,0,0,5,0,0,1\n", {}, 1, "PTMEAS outside a MEAS"),
    ("MEAS/PLANE,F(A),3\nPTMEAS/CART,0,0,5,0,0,1\n", {}, 1, "has no ENDMES"),
    ("MEAS/PLANE,F(A),3\nMEAS/PLANE,F(B),3\n", {}, 2, "MEAS inside the MEAS block of line 1"),
    ("ENDMES\n", {}, 1, "ENDMES without MEAS"),
    ("MEAS/PLANE,F(A),1\nENDMES\n", {}, 1, "has no PTMEAS points"),
    ("MEAS/PLANE,F(A),3\nPTMEAS/CART,0,0,x5,0,0,1\nENDMES\n", {}, 2,
     "PTMEAS z = 'x5' is not a number"),
    ("MEAS/PLANE,F(A),3\nPTMEAS/POL,10,45,5\nENDMES\n", {}, 2, "only CART coordinates"),
    ("MEAS/PLANE,F(A),3\nPTMEAS/CART,0,0\nENDMES\n", {}, 2, "PTMEAS has 2 values, expected 3"),
    ("MEAS/PLANE,A,3\n", {}, 1, "is not a feature label like F(NAME)"),
    ("MEAS/PLANE\n", {}, 1, "MEAS needs a feature type and a label"),
    ("MEAS/PLANE,F(A),2\nPTMEAS/CART,0,0,5\nPTMEAS/CART,1,0,5\nENDMES\n", {}, 2,
     "plane A has 2 points: fewer than three"),
    (PLANE_BLOCK + PLANE_BLOCK, {}, 6, "F(A) is measured twice (first on line 1)"),
    ("FA(A)=FEAT/PLANE,CART,0,0,0,0,0,1\nFA(A)=FEAT/PLANE,CART,0,0,1,0,0,1\n", {}, 2,
     "FA(A) is defined twice, differently"),
    ("FA(A)=FEAT/PLANE,CART,0,0,0,0,0\n", {}, 1, "has 5 values, expected 6"),
    ("FA(A)=FEAT/PLANE,CART,0,0,0,0,0,0\n", {}, 1, "is a zero vector"),
    ("FA(A)=FEAT/\n", {}, 1, "FEAT without a feature type"),
    ("F(A) =\n", {}, 1, "is not followed by a statement"),
    ("CONST/PLANE,F(A),BF,FA(P1),FA(P2),FA(P3)\n", {}, 1,
     "CONST/PLANE uses P1, which is not a measured point feature"),
    ("F(A)=FEAT/PLANE,CART,0,0,0,0,0,1\n", {}, None, "no measured plane in the file (found: "
                                                     "A (a PLANE with only its nominal"),
    ("FA(A)=FEAT/PLANE,CART,0,0,0,0,0,1\nMEAS/CIRCLE,F(A),1\nPTMEAS/CART,0,0,0\nENDMES\n", {},
     1, "feature A is both a PLANE and a CIRCLE"),
    ("$$ nothing but a comment\n", {}, None, "no measured plane in the file (found: no "),
])
def test_rejections_name_file_line_and_what(tmp_path, text, options, line, words):
    path = write(tmp_path, "pose_1.dmo", text)
    with pytest.raises(InputError) as caught:
        read_dmis(path, **options)
    assert words in caught.value.message
    assert caught.value.file == path
    assert caught.value.line == line


def test_no_pose_in_the_name_is_an_error_unless_given(tmp_path):
    path = write(tmp_path, "platform.dmo", PLANE_BLOCK)
    with pytest.raises(InputError, match="no pose number in the file name"):
        read_dmis(path)
    assert read_dmis(path, pose=0).planes[0].pose == 0


def test_generous_syntax_case_spaces_signs_comments_and_endfil(tmp_path):
    text = ("units / mm , angdec\n"
            "meas / plane , f( Top ) , 3   $$ probe it\n"
            "ptmeas/cart,+0.0,-0.0,+5.0E+0,0,0,1\n"
            "$$ PTMEAS/CART,99,99,99 (commented out)\n"
            "goto/5,5,50\n"
            "Ptmeas/Cart, 10 ,0, 5, $\n"
            "$\n"
            " 0,0,1\n"
            "PTMEAS/CART,0,10,5,0,0,1\n"
            "endmes\n"
            "FILNAM/'a $$ text with dollars $'\n"
            "ENDFIL\n"
            "this is after the end and not DMIS at all ,,, $$\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error", ThreePlanesWarning)
        plane = read_dmis(write(tmp_path, "p_2.dms", text)).planes[0]
    assert plane.label == "Top" and plane.lines == [3, 6, 9]
    np.testing.assert_array_equal(plane.xyz, [[0, 0, 5], [10, 0, 5], [0, 10, 5]])


def test_units_other_than_mm_and_inch_that_dmis_defines(tmp_path):
    text = "UNITS/CM,ANGDEC\n" + PLANE_BLOCK
    plane = read_dmis(write(tmp_path, "p_2.dmi", text)).planes[0]
    np.testing.assert_allclose(plane.xyz, [[0, 0, 50], [100, 0, 50], [0, 100, 50]])


def test_user_units_apply_without_a_units_statement(tmp_path):
    plane = read_dmis(write(tmp_path, "p_2.dmi", PLANE_BLOCK), units="inch").planes[0]
    np.testing.assert_allclose(plane.xyz[1], [254.0, 0, 127.0])


def test_warnings_count_mismatch_non_unit_and_disagreeing_fitted_normal(tmp_path):
    text = ("MEAS/PLANE,F(A),4\nPTMEAS/CART,0,0,5,0,0,1\nPTMEAS/CART,10,0,5,0,0,2\n"
            "PTMEAS/CART,0,10,5,0,0,1\nENDMES\n"
            "FA(A)=FEAT/PLANE,CART,3,3,5,0,0.2,1\n")
    with pytest.warns(ThreePlanesWarning) as record:
        read_dmis(write(tmp_path, "p_2.dmo", text))
    messages = [str(w.message) for w in record]
    assert any(":1: MEAS/PLANE of F(A) announces 4 points, its block has 3" in m
               for m in messages), messages
    assert any(":3: 1 of 3 probe vectors of plane A are not unit vectors (length 2)" in m
               for m in messages), messages
    assert any(":6: the normal of the fitted plane A is not a unit vector" in m
               for m in messages), messages
    assert any(":6: the fitted normal of plane A differs from the normal of its points by "
               "11.3 deg" in m for m in messages), messages


def test_a_fitted_normal_pointing_inward_is_reported(tmp_path):
    # probe vectors say +z (outward), the CMM's fitted plane says -z: a sign mix-up
    text = PLANE_BLOCK + "FA(A)=FEAT/PLANE,CART,3,3,5,0,0,-1\n"
    with pytest.warns(ThreePlanesWarning, match="differs from the normal of its points by "
                                                "180.0 deg"):
        read_dmis(write(tmp_path, "p_2.dmo", text))


def test_one_or_two_points_next_to_a_fitted_plane_use_the_fitted_plane(tmp_path):
    text = ("MEAS/PLANE,F(A),1\nPTMEAS/CART,0,0,5,0,0,1\nENDMES\n"
            "FA(A)=FEAT/PLANE,CART,0,0,5,0,0,1\n")
    with pytest.warns(ThreePlanesWarning, match="only 1 point: the CMM's fitted plane"):
        plane = read_dmis(write(tmp_path, "p_2.dmo", text)).planes[0]
    assert len(plane.xyz) == 0 and plane.fitted is not None
