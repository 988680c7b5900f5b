"""Diagnostics travel with the results, not through the global warnings module."""
import threading
import warnings

import pytest

from ThreePlanesWorkbench.core.diagnostics import (NOTE, WARNING, Diagnostic, Diagnostics,
                                                   ThreePlanesWarning, collector, gathering)
from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.formats.load import read_points

#: A points CSV whose plane A has all-zero probe vectors (a reader's diagnostic, line 2).
ZERO_VECTORS = ("pose,plane,x,y,z,i,j,k\n"
                "0,A,0,0,0,0,0,0\n0,A,1,0,0,0,0,0\n0,A,0,1,0,0,0,0\n")


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_a_diagnostic_names_its_location_as_an_error_does():
    assert str(Diagnostic("odd", file="a.csv", line=3)) == "a.csv:3: odd"
    assert str(Diagnostic("odd", line=3)) == "line 3: odd"
    assert str(Diagnostic("odd", file="a.qif", element="Feature[2]")) == "a.qif: Feature[2]: odd"
    assert str(Diagnostic("odd")) == "odd"


def test_diagnostics_keep_one_of_each_and_report_as_they_come():
    seen = []
    found = Diagnostics(report=seen.append)
    found.warn("odd", file="a.csv", line=2)
    found.warn("odd", file="a.csv", line=2)      # the same plane fitted twice
    found.warn("odd", file="a.csv", line=3)
    assert found.messages() == ["a.csv:2: odd", "a.csv:3: odd"]
    assert seen == list(found)


def test_a_reader_gives_its_diagnostics_to_the_list_and_the_result_not_to_warnings(tmp_path):
    path = write(tmp_path, "points.csv", ZERO_VECTORS)
    found = Diagnostics()
    with warnings.catch_warnings(record=True) as issued:
        warnings.simplefilter("always")
        measurements = read_points(path, diagnostics=found)
    assert not [w for w in issued if issubclass(w.category, ThreePlanesWarning)]
    assert [(d.file, d.line) for d in found] == [(path, 2)]
    assert "probe vectors of A are all zero" in found[0].message
    assert list(measurements.diagnostics) == list(found)


def test_without_a_list_a_caller_still_hears_of_them_as_warnings(tmp_path):
    path = write(tmp_path, "points.csv", ZERO_VECTORS)
    with pytest.warns(ThreePlanesWarning, match=r"points.csv:2: the probe vectors of A"):
        measurements = read_points(path)
    assert len(measurements.diagnostics) == 1
    # collector(None) issues, collector(list) is the list; gathering keeps its own too
    assert isinstance(collector(None), Diagnostics)
    mine = Diagnostics()
    assert collector(mine) is mine
    inner = gathering(mine)
    inner.warn("odd")
    assert list(inner) == list(mine) == [Diagnostic("odd")]


def test_a_folder_s_skipped_files_are_a_note_not_a_warning(tmp_path):
    """Files left out on purpose lose no data: the interfaces show them as information."""
    folder = tmp_path / "session"
    folder.mkdir()
    write(folder, "points.csv", ZERO_VECTORS)
    write(folder, "readme.txt.bak", "a file of no known type")
    found = Diagnostics()
    read_points(str(folder), diagnostics=found)
    assert [d.kind for d in found] == [NOTE, WARNING]  # the file skipped, the zero vectors
    assert found.messages(NOTE) == [f"{folder}: skipped 1 entry of no known type: "
                                    "readme.txt.bak"]
    assert found.of_kind(WARNING) == [found[1]] and "all zero" in found[1].message
    # gathering passes the kind on; a caller with no list still hears of a note
    mine = Diagnostics()
    gathering(mine).note("left out", file="f")
    assert mine == [Diagnostic("left out", file="f", kind=NOTE)]
    with pytest.warns(ThreePlanesWarning) as issued:
        read_points(str(folder))
    assert [str(w.message) for w in issued] == found.messages()  # the note and the warning


def test_two_threads_each_get_only_their_own_diagnostics(tmp_path):
    paths = [write(tmp_path, f"points_{k}.csv", ZERO_VECTORS) for k in range(2)]
    found = [Diagnostics(), Diagnostics()]
    start = threading.Barrier(2)

    def work(k):
        start.wait()
        for _ in range(20):
            read_points(paths[k], diagnostics=found[k])

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert [{d.file for d in f} for f in found] == [{paths[0]}, {paths[1]}]


def test_a_calibration_returns_its_diagnostics_with_its_result():
    twin = make_twin(seed=3)
    h = twin.calibration_motors(4)      # too few poses for the 57 unknowns: rank short
    measurements = twin.measure(h)
    found = Diagnostics()
    with warnings.catch_warnings(record=True) as issued:
        warnings.simplefilter("always")
        result = calibrate(default_nominal(), measurements, {k: row for k, row in enumerate(h)},
                           diagnostics=found)
    assert not [w for w in issued if issubclass(w.category, ThreePlanesWarning)]
    texts = result.diagnostics.messages()
    assert any("combinations of the unknowns" in t for t in texts), texts
    assert list(result.diagnostics) == list(found)
