"""Command line: ``/usr/bin/python3 -m ThreePlanesWorkbench COMMAND ...`` (SPEC.md section 3).

Each command lives in its own module ``ThreePlanesWorkbench.cli.<module>``
exposing ``add_arguments(parser)`` and ``run(args, diagnostics) -> int``: it
parses, calls the use cases (``ThreePlanesWorkbench.usecases``) and prints.
Modules load lazily, so ``--help`` is fast.

Exit status: 0 on success; 2 on bad input, with one line on stderr naming the
file, the line and what is wrong (an :class:`InputError`); 130 when interrupted (Ctrl-C: one line ``error: interrupted``); 141
when the reader of the standard output closed it before the command was done
(``... | head -1``: quietly, as ``cat`` or ``yes`` end by SIGPIPE, so that a
script with ``set -o pipefail`` knows the output was cut short); anything else
is a bug.

Dispatcher rules common to every command:

- an option value that starts with ``-`` and is a number or a list of them
  (``--pose -1,2,-1,0.5,-0.3,1``, ``--stroke -40:40``, ``--seed -1``) is that
  option's value, as if given ``--pose=-1,...``: argparse alone takes it for an
  option and says "expected one argument";
- ``-`` for an output file (``--out``, ``--uncertainty``, ``--motors-out``)
  means the standard output, as ``--log -`` means stderr: the file goes to
  ``/dev/stdout`` and what the command prints goes to stderr, so the standard
  output holds the file alone. Output folders cannot be the standard output.

Diagnostics (``core.diagnostics``: what the work found odd but not wrong) are
printed as ``warning: ...`` lines (a note, something left out on purpose such as
a folder's files of no known type, as a ``note: ...`` line), held back until the command ends: on bad
input the one error line is all stderr gets, as the SPEC requires, and a
warning about input that is then refused would only mislead. ``robot session``
prints them at once: a session runs for hours, drives hardware and interleaves
them with its progress. Python warnings are held and printed the same way; a
ThreePlanesWarning among them (the document layer of ``demo`` still issues its
diagnostics so) is printed as a ``warning:`` line too.
"""

import argparse
import importlib
import math
import os
import re
import select
import sys
import warnings

from ThreePlanesWorkbench import __version__
from ThreePlanesWorkbench.core.diagnostics import Diagnostics, ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError, quoted

#: command -> (module, one-line help). Order as in SPEC.md section 3.
COMMANDS = {
    "planes": ("planes", "fit the three planes of every pose: pose,plane,x,y,z,i,j,k,..."),
    "frames": ("frames", "measured platform frames: bTp(k) per pose (mTp with --absolute)"),
    "calibrate": ("calibrate", "identify the 60 geometric parameters (--method full|seed)"),
    "ik": ("ik", "inverse kinematics: motor displacements of poses"),
    "fk": ("fk", "forward kinematics: poses of motor displacements"),
    "plan": ("plan", "choose K measurement poses that make the calibration most accurate"),
    "verify": ("verify", "pose errors reached - desired from CMM points (paper IV.B, Table II)"),
    "robot": ("robot", "drive the robot's controller: ports, move, home, session run/resume"),
    "simulate": ("simulate", "the digital twin: a robot and CMM whose truth is known"),
    "demo": ("demo", "the main job on the embedded default (see the README)"),
}

#: 128 + SIGINT and 128 + SIGPIPE, the statuses of a process ended by those signals.
INTERRUPTED = 130
BROKEN_PIPE = 141

#: Option destinations that name an output file: ``-`` there is the standard output.
OUTPUT_FILES = ("out", "uncertainty", "motors_out")
#: Output folders (command -> destinations): ``-`` there is refused.
OUTPUT_FOLDERS = {"simulate": ("out",), "demo": ("out",), "robot": ("out", "export")}
STDOUT = "/dev/stdout"

#: A number or a list of numbers separated by ``,``, ``:`` or ``;``, starting with ``-``.
_UNSIGNED = r"(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_NEGATIVE_NUMBERS = re.compile(rf"-{_UNSIGNED}(?:\s*[,:;]\s*[+-]?{_UNSIGNED})*")


def _usage():
    width = max(len(c) for c in COMMANDS)
    lines = ["usage: python3 -m ThreePlanesWorkbench COMMAND [options]", "",
             "CMM-based calibration of a six-track parallel robot (three-planes method).", "",
             "commands:"]
    lines += [f"  {name:<{width}}  {text}" for name, (_, text) in COMMANDS.items()]
    lines += ["", "Run 'python3 -m ThreePlanesWorkbench COMMAND --help' for a command's options."]
    return "\n".join(lines)


def _load(name):
    return importlib.import_module(f"ThreePlanesWorkbench.cli.{COMMANDS[name][0]}")


#: (command, action) whose warnings are printed as they come (see the module docstring).
LIVE_WARNINGS = {("robot", "session")}


def _warning_text(message, category, filename, lineno, line=None):
    if issubclass(category, ThreePlanesWarning):
        return f"warning: {message}\n"
    return warnings.formatwarning(message, category, filename, lineno, line)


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

    :func:`_join_negative_values` needs to know which options take a value;
    argparse keeps that in private attributes, so the parser records it as the
    options are added (``add_argument`` and ``add_subparsers`` are public).
    Subcommand parsers are made of this class too (argparse's default).
    """

    def __init__(self, *args, **kwargs):
        self.long_options = {}      # "--name" -> takes one value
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
                self.long_options[option] = action.nargs in (None, "?")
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
            return self.long_options[token]
        if not self.allow_abbrev:
            return False
        matches = [o for o in self.long_options if o.startswith(token)]
        return len(matches) == 1 and self.long_options[matches[0]]


def _join_negative_values(parser, argv):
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


#: Options whose empty value means something (``--faults ""``: none).
EMPTY_ALLOWED = ("faults",)


def _refuse_empty_values(args):
    """:class:`InputError` naming the first option given an empty value (``--out ""``:
    no file, folder or number is named by nothing; the system's own message would
    name no file)."""
    for dest, value in vars(args).items():
        values = value if isinstance(value, list) else [value]
        if dest not in EMPTY_ALLOWED and any(isinstance(v, str) and not v.strip()
                                             for v in values):
            among = f" among its {len(values)} values" if len(values) > 1 else ""
            raise InputError(f"--{dest.replace('_', '-')}: an empty value{among} (it names "
                             f"nothing)")


def _standard_output_options(name, args):
    """Map ``-`` of the output file options to ``/dev/stdout``; True when one was.

    Several outputs on ``-`` follow each other there, in the order the command
    writes them. :class:`InputError` for ``-`` as an output folder.
    """
    mapped = False
    for dest in OUTPUT_FOLDERS.get(name, ()):
        if getattr(args, dest, None) == "-":
            raise InputError(f"--{dest.replace('_', '-')} -: the standard output cannot take "
                             "a folder (give a folder name)")
    for dest in OUTPUT_FILES:
        if dest not in OUTPUT_FOLDERS.get(name, ()) and getattr(args, dest, None) == "-":
            setattr(args, dest, STDOUT)
            mapped = True
    return mapped


def _stdout_closed():
    """Whether the standard output is a pipe whose reader has gone (poll says POLLERR)."""
    try:
        poller = select.poll()
        poller.register(sys.__stdout__.fileno(), select.POLLOUT)
        return any(event & select.POLLERR for _, event in poller.poll(0))
    except (OSError, ValueError, AttributeError):
        return False


def _silence_stdout():
    """Point the standard output at /dev/null: Python's flush at exit would otherwise
    fail again on the closed pipe and print "Exception ignored ... BrokenPipeError"."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.__stdout__.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def main(argv=None):
    """Run one command; returns the exit status (see the module docstring)."""
    try:
        return _main(argv)
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return INTERRUPTED
    except BrokenPipeError:
        if not _stdout_closed():
            raise  # another pipe or socket (a controller's link): not the reader's doing
        _silence_stdout()
        return BROKEN_PIPE


def _main(argv):
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(_usage())
        return 0 if argv else 2
    if argv[0] == "--version":
        print(__version__)
        return 0
    name = argv[0]
    if name not in COMMANDS:
        print(f"error: unknown command {name!r}\n\n{_usage()}", file=sys.stderr)
        return 2
    module = _load(name)
    parser = CommandParser(prog=f"python3 -m ThreePlanesWorkbench {name}",
                           description=COMMANDS[name][1])
    module.add_arguments(parser)
    try:
        args = parser.parse_args(_join_negative_values(parser, argv[1:]))
    except SystemExit as exc:  # --help (0) or a refused option (2, one line printed)
        return exc.code if isinstance(exc.code, int) else 2
    held = []
    live = (name, getattr(args, "action", None)) in LIVE_WARNINGS

    def tell(text):
        if live:
            sys.stderr.write(text)
        else:
            held.append(text)

    def hold_warning(message, category, filename, lineno, file=None, line=None):
        tell(_warning_text(message, category, filename, lineno, line))

    diagnostics = Diagnostics(report=lambda d: tell(f"{d.kind}: {d}\n"))
    try:
        _refuse_empty_values(args)
        to_stdout = _standard_output_options(name, args)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    previous = warnings.showwarning, sys.stdout
    warnings.showwarning = hold_warning
    if to_stdout:
        sys.stdout = sys.stderr  # the file alone on the standard output
    try:
        status = module.run(args, diagnostics) or 0
        previous[1].flush()  # a closed pipe shows here, not at exit
    except InputError as exc:
        if to_stdout and _stdout_closed():  # the file could not go to a closed pipe
            raise BrokenPipeError from None
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, BrokenPipeError):
        raise
    except BaseException:
        sys.stderr.writelines(held)
        raise
    finally:
        warnings.showwarning, sys.stdout = previous
    sys.stderr.writelines(held)
    return status
