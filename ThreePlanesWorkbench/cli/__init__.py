"""Command line: ``/usr/bin/python3 -m ThreePlanesWorkbench COMMAND ...`` (SPEC.md section 3).

Each command lives in its own module ``ThreePlanesWorkbench.cli.<module>``
exposing ``add_arguments(parser)`` and ``run(args) -> int``. Modules load
lazily, so ``--help`` is fast and a command not built yet says so.

Exit status: 0 on success; 2 on bad input, with one line on stderr naming the
file, the line and what is wrong (an :class:`InputError`); 3 for a command not
built yet; anything else is a bug.

Warnings (``warning: ...`` lines) are held back until the command ends: on bad
input the one error line is all stderr gets, as the SPEC requires, and a
warning about input that is then refused would only mislead. ``robot session``
prints them at once: a session runs for hours, drives hardware and interleaves
them with its progress.
"""

import argparse
import importlib
import sys
import warnings

from ThreePlanesWorkbench import __version__
from ThreePlanesWorkbench.errors import InputError, ThreePlanesWarning

#: command -> (module, one-line help). Order as in SPEC.md section 3.
COMMANDS = {
    "planes": ("planes", "fit the three planes of every pose: pose,plane,x,y,z,i,j,k,..."),
    "frames": ("frames", "measured platform frames: bTp(k) per pose (mTp with --absolute)"),
    "calibrate": ("calibrate", "identify the 60 geometric parameters (--method full|seed)"),
    "ik": ("ik", "inverse kinematics: motor displacements of poses"),
    "fk": ("fk", "forward kinematics: poses of motor displacements"),
    "plan": ("plan", "choose K measurement poses that make the calibration most accurate"),
    "robot": ("robot", "drive the robot's controller: ports, move, home, session run/resume"),
    "simulate": ("simulate", "the digital twin: a robot and CMM whose truth is known"),
    "demo": ("demo", "the main job on the embedded default (see the README)"),
}

NOT_BUILT = 3


def _usage():
    width = max(len(c) for c in COMMANDS)
    lines = ["usage: python3 -m ThreePlanesWorkbench COMMAND [options]", "",
             "CMM-based calibration of a six-track parallel robot (three-planes method).", "",
             "commands:"]
    lines += [f"  {name:<{width}}  {text}" for name, (_, text) in COMMANDS.items()]
    lines += ["", "Run 'python3 -m ThreePlanesWorkbench COMMAND --help' for a command's options."]
    return "\n".join(lines)


def _load(name):
    module = COMMANDS[name][0]
    try:
        return importlib.import_module(f"ThreePlanesWorkbench.cli.{module}")
    except ModuleNotFoundError as exc:
        if exc.name == f"ThreePlanesWorkbench.cli.{module}":
            return None
        raise


#: (command, action) whose warnings are printed as they come (see the module docstring).
LIVE_WARNINGS = {("robot", "session")}


def _warning_text(message, category, filename, lineno, line=None):
    if issubclass(category, ThreePlanesWarning):
        return f"warning: {message}\n"
    return warnings.formatwarning(message, category, filename, lineno, line)


def _show_warning(message, category, filename, lineno, file=None, line=None):
    sys.stderr.write(_warning_text(message, category, filename, lineno, line))


def main(argv=None):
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
    if module is None:
        print(f"error: the command {name!r} is not built yet", file=sys.stderr)
        return NOT_BUILT
    parser = argparse.ArgumentParser(prog=f"python3 -m ThreePlanesWorkbench {name}",
                                     description=COMMANDS[name][1])
    module.add_arguments(parser)
    args = parser.parse_args(argv[1:])
    held = []

    def hold_warning(message, category, filename, lineno, file=None, line=None):
        held.append(_warning_text(message, category, filename, lineno, line))

    previous = warnings.showwarning
    live = (name, getattr(args, "action", None)) in LIVE_WARNINGS
    warnings.showwarning = _show_warning if live else hold_warning
    try:
        status = module.run(args) or 0
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except BaseException:
        sys.stderr.writelines(held)
        raise
    finally:
        warnings.showwarning = previous
    sys.stderr.writelines(held)
    return status
