"""JSON documents read within limits: a nesting depth and integer digits checked first.

A hostile or broken file (a million nested brackets, a 5,000-digit integer)
is refused with an :class:`InputError` naming the file and the limit, before
Python's ``json`` spends time or stack on it.
"""

import json
import re

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.text import read_text

#: The deepest nesting of arrays and objects and the most digits of an integer a
#: JSON file may hold (an InputError naming the file, the limit and the value).
MAX_JSON_DEPTH = 64
MAX_JSON_INT_DIGITS = 30


def _json_integer(text):
    if len(text.lstrip("-")) > MAX_JSON_INT_DIGITS:
        raise ValueError(f"an integer of {len(text.lstrip('-'))} digits in the JSON: over "
                         f"the limit of {MAX_JSON_INT_DIGITS}")
    return int(text)


_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')


def json_depth(text):
    """The deepest nesting of arrays and objects in JSON ``text`` (strings skipped)."""
    code = np.frombuffer(_JSON_STRING.sub('""', text).encode("utf-8", "replace"), np.uint8)
    steps = (np.isin(code, OPENING).astype(np.int64) - np.isin(code, CLOSING))
    return int(np.cumsum(steps).max(initial=0))


#: The bytes that open and close JSON arrays and objects.
OPENING, CLOSING = np.frombuffer(b"[{", np.uint8), np.frombuffer(b"]}", np.uint8)


def load_json(text, file=None):
    """``json.loads(text)`` within :data:`MAX_JSON_DEPTH` and :data:`MAX_JSON_INT_DIGITS`,
    or an :class:`InputError` naming the file (and the line of a syntax error)."""
    depth = json_depth(text)
    if depth > MAX_JSON_DEPTH:
        raise InputError(f"JSON nested {depth} deep: over the limit of {MAX_JSON_DEPTH}",
                         file=file)
    try:
        return json.loads(text, parse_int=_json_integer)
    except json.JSONDecodeError as exc:
        raise InputError(f"not valid JSON: {exc.msg}", file=file, line=exc.lineno) from None
    except ValueError as exc:  # an integer over the limit
        raise InputError(str(exc), file=file) from None


def read_json(path):
    """The JSON document of the file ``path`` (``text.read_text``, :func:`load_json`)."""
    return load_json(read_text(path), file=path)
