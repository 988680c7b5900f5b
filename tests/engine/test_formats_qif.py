"""QIF 3 import: the real samples, point sets and ranges, compensation end to end, safety."""

import os
import warnings

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure.campaign_frames import measured_frames
from ThreePlanesWorkbench.engine.measure.campaign_planes import measured_planes
from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.formats.qif import read_qif

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
EXTERNAL = os.path.join(ROOT, "..", "shared", "external", "qif")
CORNER = os.path.join(HERE, "data", "formats", "corner_pose_6.qif")
CORNER_MAP = {"PLN_TOP": "alpha", "PLN_SIDE": "beta", "PLN_FRONT": "gamma"}


def quietly(function, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error", ThreePlanesWarning)
        return function(*args, **kwargs)


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def qif(body, units="", root='<QIFDocument xmlns="http://qifstandards.org/xsd/qif3">'):
    """A small QIF 3 document: ``units`` goes in FileUnits, ``body`` in MeasurementResults."""
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n{root}\n{units}\n'
            "<Results><MeasurementResultsSet><MeasurementResults id=\"1\">\n"
            f"{body}\n</MeasurementResults></MeasurementResultsSet></Results>\n</QIFDocument>\n")


POINTS = ('<MeasuredPointSets><MeasuredPointSet id="7" count="3">'
          "<Points>0 0 5 10 0 5 0 10 5</Points></MeasuredPointSet></MeasuredPointSets>")
PLANE = ('<MeasuredFeatures><PlaneFeatureMeasurement id="2"><Location>1 1 5</Location>'
         "<Normal>0 0 1</Normal><PointList><RangePointSetId>7</RangePointSetId></PointList>"
         "</PlaneFeatureMeasurement></MeasuredFeatures>")


def units(name=None, factor=None):
    inner = (f"<UnitName>{name}</UnitName>" if name else "") + (
        f"<UnitConversion><Factor>{factor}</Factor></UnitConversion>" if factor else "")
    return f"<FileUnits><PrimaryUnits><LinearUnit>{inner}</LinearUnit></PrimaryUnits></FileUnits>"


def test_corner_file_names_ranges_sets_and_uncompensated_centres():
    m = quietly(read_qif, CORNER)
    planes = {p.label: p for p in m.planes}
    assert sorted(planes) == ["PLN_FRONT", "PLN_SIDE", "PLN_TOP"]  # SIDE: the nominal's Name
    top, side, front = planes["PLN_TOP"], planes["PLN_SIDE"], planes["PLN_FRONT"]
    assert {p.pose for p in m.planes} == {6}
    assert all(not p.compensated and p.probe_radius == 1.5 for p in m.planes)
    np.testing.assert_array_equal(top.xyz[:, 2], [31.5] * 5)  # points 1-5 of set 41
    np.testing.assert_array_equal(side.xyz[:, 0], [101.5] * 4)  # points 6-9 of set 41
    np.testing.assert_array_equal(side.xyz[0], [101.5, 32.0, 12.5])
    assert top.ijk is None and side.ijk is None
    np.testing.assert_array_equal(front.ijk, [[0, 1, 0]] * 4)
    np.testing.assert_array_equal(top.fitted[0], [89.8, 40.7, 30.0])
    np.testing.assert_array_equal(top.fitted[1], [0, 0, 1])
    np.testing.assert_array_equal(top.nominal[0], [90, 40, 30])  # PlaneFeatureNominal 10
    np.testing.assert_array_equal(side.nominal[1], [1, 0, 0])
    assert top.lines == [39] * 5 and front.lines == [47] * 4  # the Points element's line
    assert [(o.label, o.kind) for o in m.others] == [("HOLE1", "a Circle feature")]


def test_uncompensated_centres_are_compensated_by_the_plane_fit_end_to_end():
    # The fixture's ball centres lie 1.5 mm outside faces z = 30, x = 100, y = 50 of a
    # block corner at (100, 50, 30); after import and the engine's plane fit the planes
    # must be the faces themselves (exact data: only rounding, 1e-12 mm).
    m = quietly(read_points, CORNER, CORNER_MAP)
    fits = measured_planes(m)[6]
    for name, normal, offset in (("alpha", [0, 0, 1], 30.0), ("beta", [1, 0, 0], 100.0),
                                 ("gamma", [0, 1, 0], 50.0)):
        np.testing.assert_allclose(fits[name].normal, normal, atol=1e-12)
        assert fits[name].offset == pytest.approx(offset, abs=1e-12)
    frame = measured_frames(m)[6]
    np.testing.assert_allclose(frame[:3, 3], [100.0, 50.0, 30.0], atol=1e-12)


def test_the_same_points_declared_compensated_stay_where_they_are(tmp_path):
    # Control for the test above: the 1.5 mm come from the Compensated flag.
    with open(CORNER, encoding="utf-8") as f:
        text = f.read().replace("<Compensated>false</Compensated>",
                                "<Compensated>true</Compensated>")
    m = read_points(write(tmp_path, "corner_6.qif", text), CORNER_MAP)
    assert measured_planes(m)[6]["alpha"].offset == pytest.approx(31.5, abs=1e-12)


def test_nist_style_sample_with_a_fitted_plane_only():
    path = os.path.join(EXTERNAL, "testPython30.qif")
    m = quietly(read_qif, path)
    (plane,) = m.planes
    assert (plane.pose, plane.label, len(plane.xyz)) == (30, "DAT_A", 0)
    np.testing.assert_array_equal(plane.fitted[0], [0, 0, 0])
    np.testing.assert_array_equal(plane.fitted[1], [0, 0, 1])
    assert [(o.label, o.kind) for o in m.others] == [
        ("DAT_B", "a Cylinder feature"), ("DAT_C", "a Cylinder feature"),
        ("CIRC1", "a Circle feature")]


def test_mapping_a_label_to_a_feature_that_is_not_a_plane_says_so():
    path = os.path.join(EXTERNAL, "testPython30.qif")
    with pytest.raises(InputError) as caught:
        read_points(path, {"DAT_A": "alpha", "DAT_B": "beta"})
    assert "plane label 'DAT_B' (mapped to beta) names a Cylinder feature, not a measured " \
           "plane" in str(caught.value)
    assert caught.value.file == path
    with pytest.raises(InputError, match=r"'PLN_X' \(mapped to gamma\) matches no plane "
                                         r"\(planes read: DAT_A\)"):
        read_points(path, {"DAT_A": "alpha", "PLN_X": "gamma"})


def test_results_sample_without_planes_lists_what_it_holds():
    path = os.path.join(EXTERNAL, "QIF_Results_Sample.QIF")
    with pytest.raises(InputError) as caught:
        read_qif(path, pose=0)
    assert caught.value.file == path
    assert ("no PlaneFeatureMeasurement in the file (found: TRIM1 (an EdgePoint feature), "
            "SURF1 (a Point feature), SURF2 (a Point feature), HOLE1 (a Circle feature)"
            in caught.value.message)


@pytest.mark.parametrize("unit_xml, options, scale", [
    ("", {}, 1.0),
    ("", {"units": "inch"}, 25.4),
    (units("inch", "0.0254"), {}, 25.4),
    (units("in"), {"units": "inch"}, 25.4),
    (units("mm", "0.001"), {"units": "mm"}, 1.0),
    (units("meter", "1"), {}, 1000.0),
])
def test_file_units(tmp_path, unit_xml, options, scale):
    plane = quietly(read_qif, write(tmp_path, "p_1.qif", qif(POINTS + PLANE, unit_xml)),
                    **options).planes[0]
    np.testing.assert_allclose(plane.xyz[1], [10 * scale, 0, 5 * scale], rtol=1e-15)
    np.testing.assert_allclose(plane.fitted[0], [scale, scale, 5 * scale], rtol=1e-15)


BILLION_LAUGHS = ('<?xml version="1.0"?>\n<!DOCTYPE lolz [\n <!ENTITY lol "lol">\n'
                  ' <!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">\n]>\n'
                  "<QIFDocument>&lol2;</QIFDocument>\n")
EXTERNAL_ENTITY = ('<?xml version="1.0"?>\n<!DOCTYPE q [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
                   "\n<QIFDocument>&x;</QIFDocument>\n")


@pytest.mark.parametrize("text, line, words", [
    (BILLION_LAUGHS, 2, "a DOCTYPE declaration: refused"),
    (EXTERNAL_ENTITY, 2, "a DOCTYPE declaration: refused"),
    ('<?xml version="1.0"?>\n<QIFDocument>\n<a></b>\n</QIFDocument>', 3,
     "not well-formed XML: mismatched tag"),
    ("", 1, "not well-formed XML: no element found"),
    ('<QIFDocument xmlns="http://qifstandards.org/xsd/qif2"><FeatureActuals/></QIFDocument>',
     1, "QIF 2 is not supported"),
    ('<QIFDocument versionQIF="2.1"/>', 1, "QIF 2 is not supported"),
    ("<svg/>", 1, "not a QIF document (the root element is <svg>)"),
    ('<QIFDocument xmlns="urn:other"/>', 1, "unknown QIF namespace 'urn:other'"),
    (qif(PLANE.replace("<Normal>0 0 1</Normal>", "")), 5, "plane id2 has a Location but no "
                                                          "Normal"),
    (qif(PLANE.replace("0 0 1", "0 0")), 5, "Normal has 2 numbers, expected 3"),
    (qif(PLANE.replace("1 1 5", "1 1 five")), 5, "Location = 'five' is not a number"),
    (qif(PLANE), 5, "RangePointSetId '7' names no MeasuredPointSet"),
    (qif(POINTS + PLANE.replace("<RangePointSetId>", '<RangePointSetId range="2 4">')), 5,
     "range 2 4 is outside the 3 points of MeasuredPointSet 7"),
    (qif(POINTS + PLANE.replace("<RangePointSetId>", '<RangePointSetId range="1-3">')), 5,
     "range '1-3' is not 'first last'"),
    (qif(POINTS.replace('count="3"', 'count="4"') + PLANE), 5, "count='4' but Points holds 3"),
    (qif(POINTS.replace("0 10 5", "0 10") + PLANE), 5, "Points holds 8 numbers, not x y z"),
    (qif(POINTS.replace("0 10 5", "0 1O 5") + PLANE), 5,
     "a number of Points = '1O' is not a number"),
    (qif(POINTS.replace("</Points>", "</Points><Compensated>false</Compensated>") + PLANE), 5,
     "uncompensated points (ball centres) but no ProbeRadius"),
    (qif(POINTS.replace("</Points>", "</Points><Compensated>maybe</Compensated>") + PLANE), 5,
     "Compensated 'maybe' is not true or false"),
    (qif(POINTS.replace("</Points>", "</Points><ProbeRadius>-1</ProbeRadius>") + PLANE), 5,
     "ProbeRadius is negative"),
    (qif(POINTS.replace("</Points>", "</Points><Normals>0 0 1</Normals>") + PLANE), 5,
     "1 Normals for 3 Points"),
    (qif(POINTS + PLANE, units("furlong")), 3, "unknown unit 'furlong'"),
    (qif(POINTS + PLANE, units("mm", "-1")), 3, "is not positive"),
    (qif(POINTS + PLANE.replace("<Location>", "<FeatureItemId>8</FeatureItemId><Location>")
         + PLANE.replace('id="2"', 'id="3"').replace("<Location>", "<FeatureItemId>8"
                                                      "</FeatureItemId><Location>"),
         root='<QIFDocument xmlns="http://qifstandards.org/xsd/qif3"><Features><FeatureItems>'
              '<PlaneFeatureItem id="8"><FeatureName>TOP</FeatureName></PlaneFeatureItem>'
              "</FeatureItems></Features>"), 5, "two planes are named 'TOP'"),
    (qif(POINTS.replace("0 10 5", "20 0 5") + PLANE.replace("<Location>1 1 5</Location>"
                                                           "<Normal>0 0 1</Normal>", "")), 5,
     "lie on a line"),
    (qif("<MeasuredFeatures><CircleFeatureMeasurement id=\"4\"/></MeasuredFeatures>"), None,
     "no PlaneFeatureMeasurement in the file (found: id4 (a Circle feature))"),
])
def test_rejections_name_file_line_and_element(tmp_path, text, line, words):
    path = write(tmp_path, "p_1.qif", text)
    with pytest.raises(InputError) as caught:
        read_qif(path)
    assert words in caught.value.message
    assert caught.value.file == path
    assert caught.value.line == line


def test_element_paths_in_messages(tmp_path):
    text = qif(POINTS + PLANE.replace("<RangePointSetId>", '<RangePointSetId range="2 9">'))
    with pytest.raises(InputError) as caught:
        read_qif(write(tmp_path, "p_1.qif", text))
    assert caught.value.element == "PlaneFeatureMeasurement id=2/PointList/RangePointSetId"
    assert str(caught.value).startswith(str(tmp_path / "p_1.qif") + ":5: PlaneFeature")


def test_units_option_contradicting_the_file_is_an_error(tmp_path):
    path = write(tmp_path, "p_1.qif", qif(POINTS + PLANE, units("mm", "0.001")))
    with pytest.raises(InputError, match="the file's unit is mm but the units option says inch"):
        read_qif(path, units="inch")


def test_two_results_with_planes_are_two_poses(tmp_path):
    text = qif(POINTS + PLANE).replace(
        "</MeasurementResultsSet>", '<MeasurementResults id="9">' + PLANE.replace(
            'id="2"', 'id="3"') + "</MeasurementResults></MeasurementResultsSet>")
    with pytest.raises(InputError, match="2 MeasurementResults hold planes"):
        read_qif(write(tmp_path, "p_1.qif", text))


def test_warnings_for_a_non_unit_or_disagreeing_normal(tmp_path):
    text = qif(POINTS + PLANE.replace("0 0 1", "0 0.3 1"))
    with pytest.warns(ThreePlanesWarning) as record:
        read_qif(write(tmp_path, "p_1.qif", text))
    messages = [str(w.message) for w in record]
    assert any("the normal of the fitted plane id2 is not a unit vector" in m for m in messages)
    assert any("the fitted normal of plane id2 differs from the normal of its points by "
               "16.7 deg" in m and "PlaneFeatureMeasurement id=2" in m for m in messages), \
        messages
