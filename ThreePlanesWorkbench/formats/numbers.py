"""Numbers as CMM files write them: a sign, a Fortran ``D`` exponent, a decimal comma.

:func:`parse_number` reads one field and names it when it is no number;
:func:`parse_number_lines` reads a whole column of fields at once, for the
streaming readers' fast path, and gives None where a field needs the former.
"""

import math
import re

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][+-]?\d+)?")
#: The characters of tokens of :data:`_NUMBER` joined by newlines.
_NUMBER_CHARACTERS = b"0123456789.eEdD+-\n"


def parse_number(token, what, file=None, line=None, element=None, decimal_comma=False):
    """``float`` of ``token``, finite, or :class:`InputError` naming ``what``.

    Accepts a sign, a decimal point, an exponent (``e``, ``E``, ``d``, ``D``) and,
    when ``decimal_comma`` is set, a comma as the decimal mark.
    """
    text = token.strip()
    if decimal_comma and "," in text and "." not in text:
        text = text.replace(",", ".", 1)
    if not _NUMBER.fullmatch(text):
        raise InputError(f"{what} = {token.strip()!r} is not a number", file=file, line=line,
                         element=element)
    value = float(text.replace("d", "e").replace("D", "e"))
    if not math.isfinite(value):
        raise InputError(f"{what} = {token.strip()!r} is out of range", file=file, line=line,
                         element=element)
    return value


def parse_number_lines(tokens, fortran=True):
    """Float array of ``tokens`` (stripped, no decimal comma), each a number
    :func:`parse_number` accepts, parsed at once; None when one of them it would
    refuse (then :func:`parse_number` of each, in its turn, names the first).
    Without ``fortran``, a ``d`` or ``D`` exponent is refused too (the tables take
    what Python's ``float`` takes).

    The tokens are checked to hold only digits, signs, points and exponent
    letters; over those characters Python's ``float`` accepts what
    :data:`_NUMBER` does, once ``d`` and ``D`` exponents are written ``e``.
    """
    text = "\n".join(tokens)
    allowed = _NUMBER_CHARACTERS if fortran else _NUMBER_CHARACTERS.translate(None, b"dD")
    if not tokens or not text.isascii() or text.encode("ascii").translate(None, allowed):
        return None
    if fortran:
        text = text.replace("d", "e").replace("D", "e")
    try:
        values = np.fromiter(map(float, text.split("\n")), dtype=float, count=len(tokens))
    except ValueError:
        return None
    return values if np.isfinite(values).all() else None


def is_number(token, decimal_comma=False):
    """True when :func:`parse_number` would accept ``token``."""
    text = token.strip()
    if decimal_comma and "," in text and "." not in text:
        text = text.replace(",", ".", 1)
    return bool(_NUMBER.fullmatch(text))
