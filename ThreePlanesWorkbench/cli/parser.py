"""The command line's argument parser: bounded numbers, one-line errors, negative values.

:class:`CommandParser` is the ``argparse.ArgumentParser`` of every command and
subcommand: an ``int`` option takes a whole number from 0 to its limit
(:data:`INT_LIMITS`), a ``float`` option a finite number within +-:data:`REAL_LIMIT`
(above zero for :data:`POSITIVE_REALS`), and a refusal is one line naming the
option. :func:`join_negative_values` writes ``--pose -1,2,...`` as
``--pose=-1,2,...`` before parsing, which argparse alone takes for an option.
"""

import argparse
import math
import re

from ThreePlanesWorkbench.core.errors import quoted

#: A number or a list of numbers separated by ``,``, ``:`` or ``;``, starting with ``-``.
_UNSIGNED = r"(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_NEGATIVE_NUMBERS = re.compile(rf"-{_UNSIGNED}(?:\s*[,:;]\s*[+-]?{_UNSIGNED})*")
#: The nargs of an option that takes exactly one value (the next token).
ONE_VALUE = (None, "?")

#: The largest value each whole-number option takes (every one takes 0 or more): a
#: count beyond the memory or time it needs is refused before any work starts.
#: simulate: 10,000 poses took 147 MB and 17 s (about 9 KB and 1.7 ms a pose).
INT_LIMITS = {
    "--poses": 100_000, "--verify": 100_000, "--count": 10_000, "--candidates": 100_000,
    "--random-plans": 1_000, "--points-per-plane": 10_000, "--outliers": 1_000_000,
    "--repeat-home": 10_000, "--seed": 2 ** 32 - 1, "--pose": 2 ** 31 - 1,
    "--baudrate": 100_000_000, "--harmonics": 2,
}


def _whole_number(option):
    """argparse type: an int from 0 to :data:`INT_LIMITS` [option]; the error names both."""
    limit = INT_LIMITS.get(option, 2 ** 31 - 1)

    def parse(text):
        value = text.strip()
        if not re.fullmatch(r"[+-]?\d{1,30}", value):
            raise argparse.ArgumentTypeError(f"{quoted(text)}: not a whole number")
        number = int(value)
        if not 0 <= number <= limit:
            raise argparse.ArgumentTypeError(f"{number}: outside 0..{limit}")
        return number
    parse.__name__ = "whole number"
    return parse


#: The largest magnitude a real-number option takes (mm, um, degrees, seconds, N,
#: mm/min: a kilometre or 30 years is no option's): beyond, squares overflow and
#: ratios become NaN deep in the work instead of being refused here.
REAL_LIMIT = 1e9
#: Real-number options that must be above zero (intervals, timeouts, feeds, factors).
POSITIVE_REALS = {"--poll", "--reply-timeout", "--timeout", "--feed", "--max-feed",
                  "--time-factor", "--cmm-timeout", "--screw-pitch", "--max-condition",
                  "--clearance"}


def _real_number(option):
    """argparse type: a finite float within +-:data:`REAL_LIMIT` (above zero for
    :data:`POSITIVE_REALS`); the error names both."""

    def parse(text):
        try:
            number = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{quoted(text)}: not a number") from None
        if not math.isfinite(number) or abs(number) > REAL_LIMIT:
            raise argparse.ArgumentTypeError(f"{number:g}: not a finite number within "
                                             f"+-{REAL_LIMIT:g}")
        if option in POSITIVE_REALS and not number > 0:
            raise argparse.ArgumentTypeError(f"{number:g}: must be above zero")
        return number
    parse.__name__ = "number"
    return parse


class CommandParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` that remembers its long options and subcommands.

    :func:`join_negative_values` needs to know which options take a value;
    argparse keeps that in private attributes, so the parser records it as the
    options are added (``add_argument`` and ``add_subparsers`` are public).
    Subcommand parsers are made of this class too (argparse's default).
    """

    def __init__(self, *args, **kwargs):
        self.long_options = {}      # "--name" -> its nargs (None: one value, 0: a flag)
        self.subcommands = {}       # name -> CommandParser
        super().__init__(*args, **kwargs)

    def error(self, message):
        """One line naming the option, as every refusal of bad input (argparse's own
        prints the usage before it): ``error: --seed -1: outside 0..4294967295``."""
        named = re.fullmatch(r"argument (--[\w-]+)[^:]*: (.*)", message, re.S)
        text = f"{named[1]} {named[2]}" if named else message
        # argparse quotes a refused value whole: a 5,000-character one is cut.
        text = re.sub(r"'([^'\n]{60,})'", lambda m: quoted(m[1]), text.replace("\n", " "))
        self.exit(2, f"error: {text} (see {self.prog} --help)\n")

    def add_argument(self, *args, **kwargs):
        option = next((a for a in args if a.startswith("--")), args[0] if args else None)
        if kwargs.get("type") is int:  # bounded (INT_LIMITS), refused before any work
            kwargs["type"] = _whole_number(option)
        elif kwargs.get("type") is float:  # finite and bounded (REAL_LIMIT), likewise
            kwargs["type"] = _real_number(option)
        action = super().add_argument(*args, **kwargs)
        for option in action.option_strings:
            if option.startswith("--"):
                self.long_options[option] = action.nargs
        return action

    def add_subparsers(self, **kwargs):
        action = super().add_subparsers(**kwargs)
        self.subcommands = action.choices  # filled as add_parser makes them
        return action

    def value_option(self, token):
        """Whether the long option ``token`` (or a unique abbreviation of it) takes one value."""
        if not token.startswith("--") or "=" in token:
            return False
        if token in self.long_options:
            return self.long_options[token] in ONE_VALUE
        if not self.allow_abbrev:
            return False
        matches = [o for o in self.long_options if o.startswith(token)]
        return len(matches) == 1 and self.long_options[matches[0]] in ONE_VALUE


def join_negative_values(parser, argv):
    """``argv`` with ``--opt -1,2`` written ``--opt=-1,2`` (see the module docstring).

    Follows the subcommands (``robot session run``) to know which options take
    a value; a value that is not a negative number (list) is left to argparse.
    """
    out, k = [], 0
    while k < len(argv):
        token = argv[k]
        if token == "--":
            return out + argv[k:]
        if token in parser.subcommands:
            parser = parser.subcommands[token]
        elif parser.value_option(token) and k + 1 < len(argv):
            value = argv[k + 1]
            out += [f"{token}={value}"] if _NEGATIVE_NUMBERS.fullmatch(value) else [token, value]
            k += 2
            continue
        out.append(token)
        k += 1
    return out
