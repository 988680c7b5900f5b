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

Dispatcher rules common to every command (the parser's in ``cli/parser.py``):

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
ThreePlanesWarning among them (a diagnostic of a function called without a
collector) is printed as a ``warning:`` line too.
"""

import importlib
import os
import select
import sys
import warnings

from ThreePlanesWorkbench import __version__
from ThreePlanesWorkbench.cli.parser import CommandParser, join_negative_values
from ThreePlanesWorkbench.core.diagnostics import Diagnostics, ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError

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
OUTPUT_FILE_OPTIONS = ("out", "uncertainty", "motors_out")
#: Output folders (command -> destinations): ``-`` there is refused.
OUTPUT_FOLDERS = {"simulate": ("out",), "demo": ("out",), "robot": ("out", "export")}
STDOUT = "/dev/stdout"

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
    for dest in OUTPUT_FILE_OPTIONS:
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
        args = parser.parse_args(join_negative_values(parser, argv[1:]))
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
