"""Delimited text lines: the separator sniffed, and the fields of a line or of many lines.

The points CSV (``formats.csv_points``) and the motors, poses and planes tables
(``formats.tables``) share these rules: a comma, semicolon, tab or spaces between
fields, quotes as in CSV, a decimal comma in all but the comma-separated style.
"""

import csv
import re
from itertools import repeat

from ThreePlanesWorkbench.formats.text import check_line_length

_DECIMAL_COMMA = re.compile(r"[+-]?\d*,\d+(?:[eE][+-]?\d+)?|[+-]?\d+")


def decides_separator(line):
    """Whether :func:`sniff_separator` decides on ``line`` (else it reads on): a reader
    that streams holds the lines before it, one word each."""
    return "\t" in line or ";" in line or "," in line or len(line.split()) > 1


def sniff_separator(lines):
    """``(delimiter, decimal_comma)`` of a table's text lines (no blank or comment lines).

    The delimiter is that of the first line that has one: tab, semicolon,
    comma, or None for spaces. Commas in a space-separated line of
    decimal-comma numbers (``1,5 2,5 3,5``) are decimal marks, not separators.
    A decimal comma is read in every style but the comma-separated one. The
    points CSV and the motors/poses tables (``formats.tables``) share this rule.
    """
    delimiter = None
    for line in lines:
        if "\t" in line or ";" in line:
            delimiter = "\t" if "\t" in line else ";"
            break
        words = line.split()
        if "," in line:
            if not (len(words) > 1 and all(_DECIMAL_COMMA.fullmatch(w) for w in words)):
                delimiter = ","
            break
        if len(words) > 1:
            break
    return delimiter, delimiter != ","


def split_fields(line, delimiter):
    """Fields of ``line`` (stripped) for a delimiter of :func:`sniff_separator`.

    Quotes are honoured as in CSV; empty fields at the end of the line are
    dropped (exports often end every line with a separator).
    """
    check_line_length(line)  # the caller names the file and line
    if delimiter is None:
        fields = line.split()
    else:
        fields = next(csv.reader([line], delimiter=delimiter, skipinitialspace=True))
    fields = [f.strip() for f in fields]
    while len(fields) > 1 and not fields[-1]:
        fields.pop()
    return fields


def split_rows(lines, delimiter):
    """``(fields, width)``: the fields of the stripped data ``lines`` split at once, all
    rows' fields in one list row after row (so that column ``k`` is ``fields[k::width]``,
    each field still to be stripped), or None when a row must go through
    :func:`split_fields`: quotes, a line ending in its separator, or rows of different
    numbers of fields.

    The fast path of the streaming readers: a part's rows split as one string.
    """
    joined = "\n".join(lines)
    if delimiter is None:
        counts = set(map(len, map(str.split, lines)))
        fields = joined.split()
    else:
        if '"' in joined or f"{delimiter}\n" in joined or joined.endswith(delimiter):
            return None
        counts = {count + 1 for count in map(str.count, lines, repeat(delimiter))}
        fields = joined.replace(delimiter, "\n").split("\n")
    if len(counts) != 1:
        return None
    return fields, counts.pop()
