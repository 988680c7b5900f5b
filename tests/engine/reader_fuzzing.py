"""What the readers' fuzz tests share: the one "read or refuse naming the file" check and
the strategies of numbers and edited files (test_formats_fuzz.py, test_readers_fuzz.py).

A reader given any bytes either returns what it read or raises an InputError that names
the file in one line a user can read; anything else (another exception, a numpy
RuntimeWarning such as an overflow) fails the test. What a result must hold, and where a
refusal must name the line, each test file checks for its own readers.
"""

import os
import tempfile
import warnings

from hypothesis import strategies as st

from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError

#: The longest error message a reader may print (a message quoting a megabyte of the
#: input is not one a user can read).
MAX_MESSAGE = 600


def read_or_refuse(reader, data, suffix, named=None):
    """Run ``reader`` on ``data`` written to a file ``fuzz_7<suffix>`` (pose 7 for the
    readers that take the pose from the name).

    Returns ``(result, None)``, or ``(None, error)`` for an InputError that names the
    file written (or ``named``) in one line of at most MAX_MESSAGE characters.
    """
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "fuzz_7" + suffix)
        with open(path, "wb") as f:
            f.write(data)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ThreePlanesWarning)
            warnings.simplefilter("error", RuntimeWarning)  # numpy overflow etc. is a bug here
            try:
                return reader(path), None
            except InputError as exc:
                text = str(exc)
                assert exc.file and (named or path) in exc.file, text     # the file is named
                assert "\n" not in text and len(text) <= MAX_MESSAGE, text[:2000]
                return None, exc


@st.composite
def edited(draw, original):
    """``original`` bytes with a few random deletions, insertions and line duplications."""
    data = bytearray(original)
    for _ in range(draw(st.integers(1, 4))):
        action = draw(st.sampled_from(["delete", "insert", "replace", "duplicate"]))
        at = draw(st.integers(0, len(data)))
        if action == "delete":
            del data[at:at + draw(st.integers(1, 40))]
        elif action == "insert":
            data[at:at] = draw(st.binary(max_size=12) | st.sampled_from(
                [b",", b";", b"\t", b"$", b"$$", b"\n", b"\r", b"-", b"e", b"1e999", b"<", b">",
                 b"</", b'"', b"'", b"(", b")", b"=", b"/", b"\xef\xbb\xbf", b"\x00", b"nan"]))
        elif action == "replace" and at < len(data):
            data[at] = draw(st.integers(0, 255))
        else:
            lines = bytes(data).split(b"\n")
            k = draw(st.integers(0, max(len(lines) - 1, 0)))
            lines.insert(k, lines[k] if lines else b"")
            data = bytearray(b"\n".join(lines))
    return bytes(data)


NUMBER = st.one_of(st.integers(-1000, 1000).map(str),
                   st.floats(allow_nan=True, allow_infinity=True, width=32).map(repr),
                   st.sampled_from(["1e308", "-0", "+5", ".5", "5.", "1,5", "1d3", "0x10", "",
                                    "1_0", "--1"]))
