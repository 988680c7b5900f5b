"""Property-based fuzzing of every reader besides the points readers (those are
tests/engine/test_formats_fuzz.py): the motors and poses tables, the robot
parameters JSON (nominal or calibrated) and a session's journal.

Two outcomes only: a result that keeps the reader's promise (finite numbers,
pose numbers whole and unique, unit track directions, a journal's header), or
an InputError naming the file, in one line of bounded length (a message quoting
a megabyte of the input is not one a user can read), and naming the line where
the reader knows it (:func:`assert_names_the_line`). Inputs are random bytes,
streams of each format's own words, and random edits of a valid file. The
parsers of option texts (plane map, stroke, gravity, model, simulator faults)
are fuzzed the same way.
"""

import json
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reader_fuzzing import NUMBER, edited, read_or_refuse

from ThreePlanesWorkbench.cli.calibrate import parse_gravity
from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.plane_map import parse_plane_map
from ThreePlanesWorkbench.core.tables import MAX_POSE
from ThreePlanesWorkbench.engine.identify.models import parse_model
from ThreePlanesWorkbench.engine.robot.params import UNIT_TOLERANCE
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.formats.tables import format_table, read_motors, read_poses
from ThreePlanesWorkbench.motion.journal import SCHEMA as JOURNAL_SCHEMA
from ThreePlanesWorkbench.motion.safety import parse_stroke
from ThreePlanesWorkbench.motion.journal import Journal
from ThreePlanesWorkbench.motion.simulator import parse_faults
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters

# TP_FUZZ_EXAMPLES=5000 for a long hunt; the default keeps the suite at a few seconds.
FUZZ = settings(max_examples=int(os.environ.get("TP_FUZZ_EXAMPLES", "60")), deadline=None,
                database=None, suppress_health_check=[HealthCheck.too_slow])

NOMINAL = make_twin(seed=0).nominal
VALID = {
    "motors": format_table(["pose", "h1", "h2", "h3", "h4", "h5", "h6"],
                           [[0] + [0.0] * 6, [1, 1.5, -2.0, 0.25, 3.0, -1.0, 0.5],
                            [2, -0.5, 1.0, 2.0, -3.0, 0.0, 1.25]]).encode(),
    "poses": format_table(["pose", "x", "y", "z", "phi", "theta", "psi"],
                          [[0] + [0.0] * 6, [1, 1.0, 2.0, -1.0, 0.5, -0.3, 1.0],
                           [2, -2.0, 0.5, 3.0, -1.0, 0.2, 0.0]]).encode(),
    "parameters": NOMINAL.to_json().encode(),
    "journal": (json.dumps({"record": "session", "schema": JOURNAL_SCHEMA, "created": "x",
                            "plan": [{"pose": 1, "target": [1, 0, 0, 0, 0, 0],
                                      "h": [0.5] * 6}]}) + "\n"
                + json.dumps({"record": "pose", "pose": 1, "h": [0.5] * 6}) + "\n").encode(),
}


def check_table(table, columns):
    poses, values = table
    assert poses.dtype.kind == "i" and values.shape == (len(poses), columns)
    assert np.all((0 <= poses) & (poses <= MAX_POSE)) and len(set(poses.tolist())) == len(poses)
    assert np.all(np.isfinite(values))
    assert set(table.lines) == set(poses.tolist())


def check_parameters(params):
    for values in (params.P, params.B, params.u, params.l):
        assert np.all(np.isfinite(values))
    assert np.all(np.abs(np.linalg.norm(params.u, axis=1) - 1.0) <= UNIT_TOLERANCE)
    assert np.all(params.l > 0)


def check_journal(journal):
    assert journal.header["record"] == "session" and journal.header["schema"] == JOURNAL_SCHEMA
    assert all(isinstance(r, dict) and "record" in r for r in journal.records)


READERS = {
    "motors": (read_motors, ".csv", lambda t: check_table(t, 6)),
    "poses": (read_poses, ".csv", lambda t: check_table(t, 6)),
    "parameters": (lambda p: read_parameters(p, diagnostics=Diagnostics()), ".json",
                   check_parameters),
    "journal": (lambda p: Journal.open(p, diagnostics=Diagnostics()), ".jsonl",
                check_journal),
}


#: The refusals of a table that has no line to name.
WHOLE_TABLE_REFUSALS = ("the file is empty",)
#: The parameters' refusals that come before the JSON is parsed, where the line is known
#: (the checks of the parsed document have lost where a value stood).
PARAMETERS_TEXT_REFUSALS = ("not valid JSON", "binary data")


def assert_names_the_line(kind, error, data):
    """A refusal names a line of the file wherever the reader knows one: every refusal of
    a table but an empty file's, every refusal of a journal (one record a line), the
    parameters' refusals of their text (JSON syntax, a NUL byte)."""
    knows_the_line = (kind == "journal"
                      or kind in ("motors", "poses")
                      and not error.message.startswith(WHOLE_TABLE_REFUSALS)
                      or kind == "parameters"
                      and error.message.startswith(PARAMETERS_TEXT_REFUSALS))
    if not knows_the_line:
        return
    lines = max(data.count(b"\n"), len(data.splitlines())) + 1
    assert error.line is not None and 1 <= error.line <= lines, (error.line, str(error))
    assert str(error).startswith(f"{error.file}:{error.line}: "), str(error)


def read_kind_or_refuse(kind, data):
    """Run the reader of ``kind`` on ``data``; only a located InputError may escape."""
    reader, suffix, check = READERS[kind]
    result, refusal = read_or_refuse(reader, data, suffix)
    if refusal is not None:
        assert_names_the_line(kind, refusal, data)
        return None
    check(result)
    return result


TABLE_WORDS = ["pose", "h1", "h2", "h3", "h4", "h5", "h6", "x", "y", "z", "phi", "theta",
               "psi", "# note", '"1,5"', "0", "1", "2", "2147483647", "2147483648", "-1",
               "1_0", "\u0663", "1e999", "nan", "1,5"]


@st.composite
def table_text(draw, words=TABLE_WORDS, separators=(",", ";", "\t", " ")):
    """Lines of table words and numbers (named steps: hypothesis prints them when a case
    fails, and cannot print a lambda of another module)."""
    lines = []
    for _ in range(draw(st.integers(0, 14))):
        fields = draw(st.lists(st.one_of(NUMBER, st.sampled_from(words)), max_size=8))
        lines.append(draw(st.sampled_from(separators)).join(fields))
    return "\n".join(lines).encode("utf-8")


def json_values():
    leaves = st.one_of(st.none(), st.booleans(), st.integers(-10 ** 30, 10 ** 30),
                       st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8))
    return st.recursive(leaves, lambda inner: st.lists(inner, max_size=7)
                        | st.dictionaries(st.sampled_from(
                            ["P", "B", "u", "l", "stroke", "links", "schema", "units", "record",
                             "pose", "h", "target", "plan", "x"]), inner, max_size=6),
                        max_leaves=40)


def json_bytes(value):
    return json.dumps(value).encode()


@st.composite
def parameter_documents(draw):
    """The parameters JSON with random parts replaced: deep enough to reach the checks."""
    data = json.loads(NOMINAL.to_json())
    for _ in range(draw(st.integers(1, 3))):
        where = draw(st.sampled_from(["doc", "link", "field", "item"]))
        link = data["links"][draw(st.integers(0, 5))] if isinstance(data.get("links"), list) \
            and len(data["links"]) == 6 and all(isinstance(x, dict) for x in data["links"]) \
            else None
        value = draw(json_values())
        if where == "doc":
            data[draw(st.sampled_from(["schema", "units", "links", "model", "extra"]))] = value
        elif link is not None and where == "link":
            link[draw(st.sampled_from(["P", "B", "u", "l", "stroke"]))] = value
        elif link is not None and isinstance(link.get("P"), list) and link["P"]:
            link["P"][draw(st.integers(0, len(link["P"]) - 1))] = value
    return json.dumps(data, allow_nan=True).encode()


@st.composite
def journals(draw):
    header = {"record": "session", "schema": draw(st.sampled_from([JOURNAL_SCHEMA, "x", 1])),
              "plan": draw(json_values())}
    lines = [json.dumps(header)] + [json.dumps(draw(json_values()) if draw(st.booleans()) else
                                               {"record": draw(st.sampled_from(
                                                   ["pose", "event", "points", "x"])),
                                                "pose": draw(json_values())})
                                    for _ in range(draw(st.integers(0, 4)))]
    tail = draw(st.sampled_from(["\n", "", "\n{\"record\": \"po", "\n\xff\n"]))
    return ("\n".join(lines) + tail).encode("utf-8", "surrogatepass")


GENERATED = {
    "motors": table_text(),
    "poses": table_text(),
    "parameters": st.one_of(parameter_documents(), json_values().map(json_bytes)),
    "journal": journals(),
}


@pytest.mark.parametrize("kind", sorted(READERS))
@FUZZ
@given(data=st.binary(max_size=300))
def test_random_bytes(kind, data):
    read_kind_or_refuse(kind, data)


@pytest.mark.parametrize("kind", sorted(READERS))
@FUZZ
@given(data=st.data())
def test_streams_of_the_formats_own_words(kind, data):
    read_kind_or_refuse(kind, data.draw(GENERATED[kind]))


@pytest.mark.parametrize("kind", sorted(READERS))
@FUZZ
@given(data=st.data())
def test_random_edits_of_a_valid_file(kind, data):
    read_kind_or_refuse(kind, data.draw(edited(VALID[kind])))


@pytest.mark.parametrize("kind", sorted(READERS))
def test_the_valid_files_read(kind):
    assert read_kind_or_refuse(kind, VALID[kind]) is not None


@pytest.mark.parametrize("kind, data", [
    ("parameters", b"[" * 100_000 + b"]" * 100_000),
    ("journal", b"[" * 100_000 + b"]" * 100_000 + b"\n"),
    ("parameters", b'{"links": "' + b"x" * 1_000_000 + b'"}'),
    ("motors", b"pose,h1,h2,h3,h4,h5,h6\n" + b"9" * 5000 + b",0,0,0,0,0,0\n"),
])
def test_hostile_files(kind, data):
    read_kind_or_refuse(kind, data)


OPTION_WORDS = ["alpha", "beta", "gamma", "=", ",", ":", ";", "@", "PLN_A", "drive",
                "compliance", "geometric", "error", "alarm", "drop", "silence", "-", " "]


@pytest.mark.parametrize("parse, refusal", [
    (parse_plane_map, InputError), (parse_stroke, InputError), (parse_gravity, InputError),
    (parse_model, ValueError), (parse_faults, ValueError)])
@FUZZ
@given(text=st.text(max_size=40) | st.lists(st.one_of(NUMBER, st.sampled_from(OPTION_WORDS)),
                                             max_size=10).map("".join))
def test_option_parsers(parse, refusal, text):
    """The parsers of option texts: a value, or their one refusal (the CLI names the option)."""
    try:
        parse(text)
    except refusal as exc:
        assert "\n" not in str(exc)
