"""One way for the engine tests to run ``python3 -m ThreePlanesWorkbench ...``.

:func:`run_cli` runs the command inside the test's own interpreter (the
dispatcher's ``main`` with the standard streams captured, from ``ROOT`` or
``cwd``), which saves the interpreter's start and the imports of every run
(about half a CPU second each). The result is a ``subprocess.CompletedProcess``
as a process would give: ``returncode``, ``stdout``, ``stderr``.

A process is started instead where one is what the test is about or where
a run would not be the same inside: ``process=True``; an environment or a
standard input of the caller's (``env=``, ``input=``); an argument ``-`` or one
under ``/dev/`` (the file goes to the process's file descriptor 1, not to
``sys.stdout``); and the ``robot`` and ``demo`` commands (serial links,
threads, signal handlers, a session's hours).
"""

import contextlib
import io
import os
import subprocess
import sys
import traceback
import warnings

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
IN_PROCESS_COMMANDS = ("planes", "frames", "calibrate", "ik", "fk", "plan", "verify",
                       "simulate")


def run_cli(*args, cwd=None, process=False, timeout=300, **options):
    """Run the command line with ``args``; a ``CompletedProcess`` (text output)."""
    argv = [str(a) for a in args]
    if process or options or not _same_in_process(argv):
        env = options.pop("env", None) or dict(os.environ)
        env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")  # any cwd
        return subprocess.run([sys.executable, "-m", "ThreePlanesWorkbench", *argv],
                              cwd=cwd or ROOT, capture_output=True, text=True,
                              timeout=timeout, env=env, **options)
    from ThreePlanesWorkbench import cli
    out, err = io.StringIO(), io.StringIO()
    here = os.getcwd()
    # A fresh interpreter's warning filters: each run shows its warnings once, as a
    # process would, whatever an earlier run in this interpreter showed.
    with warnings.catch_warnings(), contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        warnings.resetwarnings()
        warnings.simplefilter("default")
        for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning,
                         ResourceWarning):
            warnings.simplefilter("ignore", category)
        os.chdir(cwd or ROOT)
        try:
            status = cli.main(argv)
        except SystemExit as exc:  # argparse's usage errors, as the process would exit
            status = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
            if exc.code is not None and not isinstance(exc.code, int):
                print(exc.code, file=sys.stderr)
        except Exception:  # a bug: the traceback and status 1, as python's
            traceback.print_exc()
            status = 1
        finally:
            os.chdir(here)
    return subprocess.CompletedProcess(["python3", "-m", "ThreePlanesWorkbench", *argv],
                                       status, out.getvalue(), err.getvalue())


def one_error_line(done):
    """The one ``error:`` line of a refusal: exit status 2, nothing else on stderr (no
    traceback, no warning), as SPEC.md section 3 has bad input end."""
    assert done.returncode == 2, (done.returncode, done.stdout, done.stderr)
    assert "Traceback" not in done.stderr, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), done.stderr
    return lines[0]


def _same_in_process(argv):
    if not argv or argv[0] not in IN_PROCESS_COMMANDS:
        return False
    return not any(a == "-" or a.startswith("/dev/") or a.endswith("=-") for a in argv)
