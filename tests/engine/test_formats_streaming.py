"""Readers that stream: a bad line is reported when it is
read, not after the whole file; what a reader holds beside its results is one part of
the file; the lines and points are those of reading the file whole; progress is told.

The parts are made small here (``text.CHUNK_BYTES`` patched) so that files of a few
hundred kilobytes cross many part boundaries; the bytes read are counted by the file
object the reader opens, not timed.
"""

import io
import os
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats import csv_points, tables, text
from ThreePlanesWorkbench.formats.csv_points import read_points_csv
from ThreePlanesWorkbench.formats.load import read_points
from ThreePlanesWorkbench.formats.tables import read_motors, read_poses


class CountingFile(io.BufferedReader):
    """A binary file that adds the bytes it hands out to ``CountingFile.read_bytes``."""

    read_bytes = 0

    def read(self, size=-1):
        data = super().read(size)
        CountingFile.read_bytes += len(data)
        return data


@pytest.fixture
def counted(monkeypatch):
    """Files the readers open count their bytes read; the parts are 4 KiB."""
    CountingFile.read_bytes = 0

    def counting_open(path, mode="r", *args, **kwargs):
        assert mode == "rb"
        return CountingFile(io.FileIO(path, "rb"))

    monkeypatch.setattr(text, "open", counting_open, raising=False)
    monkeypatch.setattr(text, "CHUNK_BYTES", 4096)
    return CountingFile


def spec_rows(poses, points=4, seed=0, first=0):
    """SPEC CSV lines (header first) of ``poses`` poses of three planes."""
    rng = np.random.default_rng(seed)
    lines = ["pose,plane,x,y,z,i,j,k"]
    for pose in range(first, first + poses):
        for offset, label in enumerate(("alpha", "beta", "gamma")):
            for x, y in rng.uniform(0, 100, (points, 2)).tolist():  # floats: repr is the number
                z = 0.01 * x - 0.02 * y + 10 * offset
                lines.append(f"{pose},{label},{x!r},{y!r},{z!r},0,0,1")
    return lines


def write_lines(tmp_path, lines, name="points.csv", ending="\n"):
    path = tmp_path / name
    path.write_bytes((ending.join(lines) + ending).encode())
    return str(path)


def test_a_bad_value_on_line_2_is_reported_after_one_part_of_a_big_file(tmp_path, counted):
    lines = spec_rows(3000)                      # about 250 kB: 60 parts of 4 KiB
    lines[1] = lines[1].replace(",0,0,1", ",0,zero,1")
    path = write_lines(tmp_path, lines)
    with pytest.raises(InputError) as caught:
        read_points_csv(path)
    assert str(caught.value) == f"{path}:2: j = 'zero' is not a number"
    size = len("\n".join(lines)) + 1
    assert size > 50 * 4096
    assert counted.read_bytes <= 4096            # the first part, nothing after it


def test_a_bad_value_at_the_end_is_reported_with_its_line(tmp_path, counted):
    lines = spec_rows(3000)
    lines[-1] = lines[-1].replace(",0,0,1", ",0,0,1e999")
    path = write_lines(tmp_path, lines)
    with pytest.raises(InputError) as caught:
        read_points_csv(path)
    assert str(caught.value) == f"{path}:{len(lines)}: k = '1e999' is out of range"
    assert counted.read_bytes == len("\n".join(lines)) + 1


def test_the_text_held_is_one_part_however_long_the_file(tmp_path, monkeypatch):
    monkeypatch.setattr(text, "CHUNK_BYTES", 4096)
    lines = spec_rows(2000)
    path = write_lines(tmp_path, lines)
    longest = max(map(len, lines)) + 1
    batches = list(text.line_batches(path))
    assert len(batches) > 40
    assert max(sum(len(line) + 1 for line in batch) for _, batch in batches) <= 4096 + longest
    assert [line for _, batch in batches for line in batch] == lines + [""]
    assert [first for first, _ in batches] == list(np.cumsum(
        [1] + [len(batch) for _, batch in batches[:-1]]))


def test_the_rows_a_reader_holds_are_arrays_not_text(tmp_path, monkeypatch):
    """After a file is read the parser holds one array per kind (group, line, values,
    block start), each of one entry per row, and no line of text."""
    monkeypatch.setattr(text, "CHUNK_BYTES", 4096)
    lines = spec_rows(500)
    parser = csv_points._parse(write_lines(tmp_path, lines), None, None, None, latin1=False)
    parts = (parser.gid_parts, parser.line_parts, parser.value_parts, parser.start_parts)
    assert [len(part) for part in parts] == [1, 1, 1, 1]
    assert [len(part[0]) for part in parts] == [len(lines) - 1] * 4
    assert parser.value_parts[0].shape == (len(lines) - 1, 6)
    assert parser.unsniffed == [] and parser.before_header == [] and parser.single_rows == []


@pytest.mark.parametrize("ending", ["\n", "\r\n", "\r"])
@pytest.mark.parametrize("chunk", [1, 2, 3, 7, 64])
def test_lines_in_parts_are_the_lines_of_the_whole_text(tmp_path, ending, chunk):
    """Line endings split between two parts (a CR LF across a boundary) end one line."""
    body = ending.join(["a", "", "b;c", "", "", "défini", "x" * 20, ""]) + "\r\r\n\n\rz"
    path = tmp_path / "t.csv"
    path.write_bytes(body.encode())
    got = [line for _, batch in text.line_batches(str(path), chunk_bytes=chunk)
           for line in batch]
    assert got == text.split_lines(text.read_text(str(path)))


def test_latin1_after_non_ascii_utf8_reads_as_the_whole_file_does(tmp_path, monkeypatch):
    """A byte that is not UTF-8 after UTF-8 text that was not ASCII: the file is Latin-1
    (as read_text decodes it): the reader starts again, and the labels are Latin-1's."""
    monkeypatch.setattr(text, "CHUNK_BYTES", 256)
    lines = spec_rows(10)
    lines[1:5] = [line.replace("alpha", "alphä") for line in lines[1:5]]  # UTF-8, first part
    data = "\n".join(lines).encode() + b"\n# caf\xe9\n"   # Latin-1 in the last
    path = tmp_path / "points.csv"
    path.write_bytes(data)
    with pytest.raises(text.NotUtf8):
        list(text.line_batches(str(path)))
    labels = {p.label for p in read_points_csv(str(path)).planes}
    assert "alph\xc3\xa4" in labels                     # as data.decode("latin-1") has it


def test_points_read_in_small_parts_equal_points_read_in_one(tmp_path, monkeypatch):
    lines = spec_rows(40, seed=3)
    lines.insert(30, "# units: mm")
    lines.insert(60, "")
    lines[70] = lines[70].replace(",0,0,1", ", 0 ,0, 1")
    lines += lines[1:13]                                # pose 0 alpha measured again
    path = write_lines(tmp_path, lines, ending="\r\n")
    whole = read_points_csv(path, diagnostics=Diagnostics())
    monkeypatch.setattr(text, "CHUNK_BYTES", 97)
    parts = read_points_csv(path, diagnostics=Diagnostics())
    assert [(p.pose, p.label, p.lines) for p in parts.planes] == \
        [(p.pose, p.label, p.lines) for p in whole.planes]
    for a, b in zip(parts.planes, whole.planes):
        assert np.array_equal(a.xyz, b.xyz) and np.array_equal(a.ijk, b.ijk)
    assert parts.diagnostics.messages() == whole.diagnostics.messages()
    assert any(re.search(r"pose 0, plane alpha is given in 2 separate blocks", m)
               for m in whole.diagnostics.messages())


def test_progress_is_told_as_the_files_are_read(tmp_path, monkeypatch):
    monkeypatch.setattr(text, "CHUNK_BYTES", 4096)
    first = write_lines(tmp_path, spec_rows(300), name="a.csv")
    write_lines(tmp_path, spec_rows(300, seed=1, first=300), name="b.csv")
    told = []
    read_points([first], progress=lambda done, total: told.append((done, total)))
    size = (tmp_path / "a.csv").stat().st_size
    assert len(told) > 5
    assert all(total == size for _, total in told)
    assert [done for done, _ in told] == sorted(done for done, _ in told)
    assert told[-1][0] == size
    told.clear()
    read_points([str(tmp_path)], progress=lambda done, total: told.append((done, total)))
    both = size + (tmp_path / "b.csv").stat().st_size
    assert told[-1] == (both, both) and all(total == both for _, total in told)
    assert [done for done, _ in told] == sorted(done for done, _ in told)


def motors_lines(poses, seed=0):
    rng = np.random.default_rng(seed)
    return ["pose,h1,h2,h3,h4,h5,h6"] + [
        f"{pose}," + ",".join(repr(float(v)) for v in rng.uniform(-20, 20, 6))
        for pose in range(poses)]


def test_a_motors_table_with_a_bad_value_on_line_2_is_refused_after_one_part(
        tmp_path, counted):
    lines = motors_lines(4000)                   # about 500 kB
    lines[1] = "0,1.2.3," + lines[1].split(",", 2)[2]
    path = write_lines(tmp_path, lines, name="motors.csv")
    with pytest.raises(InputError) as caught:
        read_motors(path)
    assert str(caught.value) == f"{path}:2: h1 = '1.2.3' is not a number"
    assert counted.read_bytes <= 4096


def test_a_poses_table_with_a_pose_given_twice_at_the_end_names_both_lines(
        tmp_path, counted):
    lines = [line.replace("h", "") for line in motors_lines(4000)]
    lines[0] = "pose,x,y,z,phi,theta,psi"
    lines.append("17" + lines[18][2:])
    path = write_lines(tmp_path, lines, name="poses.csv")
    with pytest.raises(InputError) as caught:
        read_poses(path)
    assert str(caught.value) == f"{path}:{len(lines)}: pose 17 is given twice (first on line 19)"


def test_a_table_read_in_parts_is_the_table_read_in_one(tmp_path, monkeypatch):
    lines = motors_lines(700, seed=2)
    lines.insert(50, "# a comment")
    lines.insert(90, "")
    lines[120] = lines[120].replace(",", ", ")
    path = write_lines(tmp_path, lines, name="motors.csv", ending="\r\n")
    whole = read_motors(path)
    monkeypatch.setattr(text, "CHUNK_BYTES", 61)
    told = []
    parts = read_motors(path, progress=lambda done, total: told.append(done))
    assert np.array_equal(parts[0], whole[0]) and np.array_equal(parts[1], whole[1])
    assert parts.lines == whole.lines and parts.lines[0] == 2 and parts.lines[699] == 703
    assert whole[1].shape == (700, 6) and whole[0].dtype == int
    assert told == sorted(told) and told[-1] == (tmp_path / "motors.csv").stat().st_size


def test_a_folder_tells_a_big_table_by_its_header_without_reading_the_rest(
        tmp_path, counted):
    """Choosing a folder's files reads each CSV only up to its header."""
    lines = motors_lines(4000)
    path = write_lines(tmp_path, lines, name="motors.csv")
    assert csv_points.file_table_kind(path) == "motors"
    assert counted.read_bytes <= 4096


def row_by_row(monkeypatch):
    """Every part read row by row, as a part with something unusual in it is."""
    monkeypatch.setattr(csv_points._PointsParser, "_fast_rows", lambda self, n, l: False)
    monkeypatch.setattr(tables._TableParser, "_fast_rows", lambda self, n, l: False)


@pytest.mark.parametrize("style", ["spec", "semicolon decimal comma", "spaces", "shuffled",
                                   "inch header", "plain six columns"])
def test_rows_parsed_at_once_are_the_rows_parsed_one_by_one(tmp_path, monkeypatch, style):
    rng = np.random.default_rng(5)
    lines = spec_rows(30, seed=5)
    if style == "semicolon decimal comma":
        lines = [line.replace(",", ";").replace(".", ",") for line in lines]
    elif style == "spaces":
        lines = ["  ".join(line.split(",")) for line in lines]
    elif style == "shuffled":
        body = lines[1:]
        rng.shuffle(body)
        lines = lines[:1] + body
    elif style == "inch header":
        lines[0] = "pose,plane,x [in],y [in],z [in],i,j,k"
    elif style == "plain six columns":
        lines = ["XYZIJK METRIC"] + [",".join(line.split(",")[2:]) for line in lines[1:13]]
    path = write_lines(tmp_path, lines, name="alpha_3.csv")
    monkeypatch.setattr(text, "CHUNK_BYTES", 512)
    at_once = read_points_csv(path, diagnostics=Diagnostics())
    row_by_row(monkeypatch)
    one_by_one = read_points_csv(path, diagnostics=Diagnostics())
    assert [(p.pose, p.label, p.lines) for p in at_once.planes] == \
        [(p.pose, p.label, p.lines) for p in one_by_one.planes]
    for a, b in zip(at_once.planes, one_by_one.planes):
        assert np.array_equal(a.xyz, b.xyz) and np.array_equal(a.ijk, b.ijk)
        assert type(a.pose) is int and a.xyz.dtype == float
    assert at_once.diagnostics.messages() == one_by_one.diagnostics.messages()


def test_a_table_parsed_at_once_is_the_table_parsed_one_by_one(tmp_path, monkeypatch):
    lines = motors_lines(300, seed=4)
    lines[0] = "h6;h5;h4;h3;h2;h1;pose;note"
    rows = [line.split(",") for line in lines[1:]]
    lines[1:] = [";".join([v.replace(".", ",") for v in reversed(row[1:])] + [row[0], "x"])
                 for row in rows]
    path = write_lines(tmp_path, lines, name="motors.csv")
    monkeypatch.setattr(text, "CHUNK_BYTES", 512)
    at_once = read_motors(path)
    row_by_row(monkeypatch)
    one_by_one = read_motors(path)
    assert np.array_equal(at_once[0], one_by_one[0]) and at_once[0].dtype == one_by_one[0].dtype
    assert np.array_equal(at_once[1], one_by_one[1]) and at_once.lines == one_by_one.lines
    assert at_once[0].tolist() == list(range(300))


@settings(max_examples=int(os.environ.get("TP_FUZZ_EXAMPLES", "120")), deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(pieces=st.lists(st.sampled_from([b"a", b"1,2", b"\r", b"\n", b"\r\n", b"\xc3\xa4",
                                        b"\xe9", b"\xef\xbb\xbf", b"\x00", b" ", b"\xff\xfe",
                                        b"\xfe\xff"]),
                       max_size=40),
       chunk=st.integers(1, 9))
def test_any_bytes_in_parts_give_the_lines_or_the_error_of_the_whole_file(
        tmp_path, pieces, chunk):
    """Line endings, byte-order marks, UTF-8 and Latin-1 split anywhere between parts:
    the lines of read_text, or its error (a NUL byte: its line), or NotUtf8 where the
    whole file turns out Latin-1 after UTF-8 lines were given."""
    path = tmp_path / "f.csv"
    path.write_bytes(b"".join(pieces))
    try:
        whole = text.split_lines(text.read_text(str(path)))
    except InputError as exc:
        whole = str(exc)
    def lines(latin1):
        try:
            return [line for _, batch in text.line_batches(str(path), latin1=latin1,
                                                            chunk_bytes=chunk) for line in batch]
        except InputError as exc:
            return str(exc)

    try:
        parts = lines(latin1=False)
    except text.NotUtf8:
        parts = lines(latin1=True)
    assert parts == whole


def test_latin1_after_non_ascii_utf8_from_a_pipe_is_refused_naming_the_line():
    """A pipe cannot be read again from its start as Latin-1: the byte is named."""
    read, write = os.pipe()
    os.write(write, ("x\n" * 10 + "\u00e9\n").encode() + b"a\n" * 5 + b"\xe9\n")
    os.close(write)
    try:
        with pytest.raises(InputError) as caught:
            list(text.line_batches(f"/proc/self/fd/{read}", chunk_bytes=4))
    finally:
        os.close(read)
    assert caught.value.line == 17
    assert "not UTF-8 after UTF-8 text" in str(caught.value)
