"""Property-based fuzzing of every points reader: any input either reads or raises InputError.

What a reader returns must also keep the readers' promise (``plane_checks``):
finite coordinates, three or more points or a fitted plane, unit vectors.
Inputs are random bytes, streams of the formats' own words (so that the
parsers get deep), and random edits of valid files.
"""

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reader_fuzzing import NUMBER, edited, read_or_refuse

from ThreePlanesWorkbench.formats.csv_points import read_points_csv
from ThreePlanesWorkbench.formats.dmis import read_dmis
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.core.points import Measurements
from ThreePlanesWorkbench.formats.qif import read_qif

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "data", "formats")
# TP_FUZZ_EXAMPLES=5000 for a long hunt; the default keeps the suite at a few seconds.
FUZZ = settings(max_examples=int(os.environ.get("TP_FUZZ_EXAMPLES", "120")), deadline=None,
                database=None, suppress_health_check=[HealthCheck.too_slow])


def fixture_bytes(name):
    with open(os.path.join(DATA, name), "rb") as f:
        return f.read()


def read_points_or_refuse(reader, data, suffix, named=None):
    """Run ``reader`` on ``data``; only InputError may escape, naming the file written (or
    ``named``). Returns what was read: Measurements that keep the readers' promise."""
    result, refusal = read_or_refuse(reader, data, suffix, named)
    if refusal is not None:
        return None
    assert isinstance(result, Measurements)
    for plane in result.planes:
        assert np.all(np.isfinite(plane.xyz))
        assert len(plane.xyz) >= 3 or (len(plane.xyz) == 0 and plane.fitted is not None)
        if plane.ijk is not None:
            np.testing.assert_allclose(np.linalg.norm(plane.ijk, axis=1), 1.0)
        if plane.fitted is not None:
            assert abs(np.linalg.norm(plane.fitted[1]) - 1.0) < 1e-12
    return result


def text_lines(words, separators):
    line = st.lists(st.one_of(NUMBER, st.sampled_from(words)), max_size=8).flatmap(
        lambda fields: st.sampled_from(separators).map(lambda sep: sep.join(fields)))
    return st.lists(line, max_size=14).map(lambda ls: "\n".join(ls).encode("utf-8"))


CSV_WORDS = ["x", "y", "z", "i", "j", "k", "pose", "plane", "alpha", "PLN_A", "XYZIJK",
             "XYZ", "METRIC", "INCH", "units: inch", "units=mm", "# c", "X [mm]", "x (in)",
             '"a,b"', "0", "1", "0", "0", "1"]
DMIS_WORDS = ["MEAS/PLANE,F(A),3", "PTMEAS/CART", "ENDMES", "FA(A)=FEAT/PLANE,CART",
              "F(A)=FEAT/PLANE,CART", "F(P1)=FEAT/POINT,CART", "FA(P1)=FEAT/POINT,CART",
              "CONST/PLANE,F(C),BF,FA(P1),FA(P2),FA(P3)", "UNITS/INCH", "UNITS/MM", "$$",
              "$", "ENDFIL", "GOTO/1,2,3", "MEAS/POINT,F(P1),1", "F(", ")=", "'", "/"]
QIF_TAGS = ["QIFDocument", "Results", "MeasurementResults", "MeasuredFeatures",
            "PlaneFeatureMeasurement", "CircleFeatureMeasurement", "Location", "Normal",
            "PointList", "RangePointSetId", "MeasuredPointSets", "MeasuredPointSet", "Points",
            "Normals", "Compensated", "ProbeRadius", "FeatureItemId", "FileUnits",
            "PrimaryUnits", "LinearUnit", "UnitName", "UnitConversion", "Factor"]


@st.composite
def qif_trees(draw, depth=0):
    tag = "QIFDocument" if depth == 0 else draw(st.sampled_from(QIF_TAGS))
    attrs = ""
    if draw(st.booleans()):
        attrs += f' id="{draw(st.integers(1, 4))}"'
    if draw(st.booleans()):
        attrs += f' range="{draw(NUMBER)} {draw(NUMBER)}"'
    if draw(st.booleans()):
        attrs += f' count="{draw(NUMBER)}"'
    if depth == 0:
        attrs += ' xmlns="http://qifstandards.org/xsd/qif3"'
    if depth < 5 and draw(st.booleans()):
        inner = "".join(draw(st.lists(qif_trees(depth + 1), max_size=4)))
    else:
        inner = " ".join(draw(st.lists(st.one_of(NUMBER, st.sampled_from(
            ["true", "false", "mm", "inch", "1", "2", "3"])), max_size=10)))
    return f"<{tag}{attrs}>{inner}</{tag}>"


READERS = {".csv": read_points_csv, ".dmo": read_dmis, ".qif": read_qif}
GENERATED = {".csv": text_lines(CSV_WORDS, [",", ";", "\t", " ", "  "]),
             ".dmo": text_lines(DMIS_WORDS, [",", ", ", "\n", " "]),
             ".qif": qif_trees().map(lambda text: text.encode("utf-8"))}
VALID = {".csv": "corner_spec.csv", ".dmo": "corner_pose_4.dmo", ".qif": "corner_pose_6.qif"}


@FUZZ
@given(st.binary(max_size=300))
def test_random_bytes(data):
    for suffix, reader in READERS.items():
        read_points_or_refuse(reader, data, suffix)


@pytest.mark.parametrize("suffix", sorted(READERS))
@FUZZ
@given(data=st.data())
def test_streams_of_the_formats_own_words(suffix, data):
    read_points_or_refuse(READERS[suffix], data.draw(GENERATED[suffix]), suffix)


@pytest.mark.parametrize("suffix", sorted(READERS))
@FUZZ
@given(data=st.data())
def test_random_edits_of_a_valid_file(suffix, data):
    read_points_or_refuse(READERS[suffix], data.draw(edited(fixture_bytes(VALID[suffix]))),
                          suffix)


@FUZZ
@given(st.sampled_from(["corner_spec.csv", "corner_pose_4.dmo", "corner_pose_6.qif"]),
       st.sampled_from(["PLN_TOP", "pln_side", "alpha", "Beta", "HOLE1", "F1", ""])
       | st.text(max_size=30))
def test_read_points_with_any_plane_map(name, label):
    # Any map label: the plane or a clear error, never a crash.
    read_points_or_refuse(lambda _: read_points(os.path.join(DATA, name), {label: "alpha"}),
                          b"", ".csv", named=os.path.join(DATA, name))
