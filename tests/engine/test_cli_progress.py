"""Progress of long reads: a line on stderr, only on a terminal and
only after QUIET_SECONDS, updated in place and erased when the read is done."""

import io
import os
import pty
import select
import subprocess
import sys

import numpy as np

from ThreePlanesWorkbench.cli import progress
from ThreePlanesWorkbench.cli.progress import ERASE_LINE, ReadProgress

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


class Terminal(io.StringIO):
    def isatty(self):
        return True


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_nothing_is_shown_for_a_quick_read_then_a_line_rewritten_in_place():
    stream, clock = Terminal(), Clock()
    with ReadProgress("probe points", stream=stream, clock=clock) as told:
        told(10_000_000, 76_000_000)
        clock.now += progress.QUIET_SECONDS - 0.1
        told(20_000_000, 76_000_000)
        assert stream.getvalue() == ""                  # a quick read says nothing
        clock.now += 0.2
        told(31_000_000, 76_000_000)
        assert stream.getvalue() == f"\rreading probe points: 41% (31 of 76 MB){ERASE_LINE}"
        clock.now += progress.UPDATE_SECONDS / 2
        told(32_000_000, 76_000_000)                    # too soon: not rewritten
        assert stream.getvalue().count("\r") == 1
        clock.now += progress.UPDATE_SECONDS
        told(40_000_000, None)                          # a pipe: no total
        assert stream.getvalue().endswith(f"\rreading probe points: 40 MB{ERASE_LINE}")
    assert stream.getvalue().endswith(f"\r{ERASE_LINE}")  # erased once done


def test_nothing_is_shown_when_stderr_is_not_a_terminal():
    stream, clock = io.StringIO(), Clock()
    with ReadProgress("probe points", stream=stream, clock=clock) as told:
        clock.now += 10 * progress.QUIET_SECONDS
        told(1, 2)
    assert stream.getvalue() == ""


def test_frames_on_a_terminal_shows_the_read_and_erases_it(tmp_path):
    """The real command with stderr on a pseudo-terminal (the wait made zero, so that a
    small file shows it): the progress line, erased, then nothing else."""
    rng = np.random.default_rng(1)
    rows = ["pose,plane,x,y,z"]
    for pose in range(3):
        for offset, label in enumerate(("alpha", "beta", "gamma")):
            normal = np.eye(3)[offset]
            for point in rng.uniform(0, 50, (5, 3)):
                point = point - (point @ normal) * normal + normal * 10.0
                rows.append(f"{pose},{label}," + ",".join(map(repr, point.tolist())))
    points = tmp_path / "points.csv"
    points.write_text("\n".join(rows) + "\n")
    script = ("import sys; from ThreePlanesWorkbench.cli import main, progress; "
              "progress.QUIET_SECONDS = 0; sys.exit(main(sys.argv[1:]))")
    master, slave = pty.openpty()
    try:
        run = subprocess.run([sys.executable, "-c", script, "frames", "--points", str(points),
                              "--out", str(tmp_path / "poses.csv")], cwd=ROOT,
                             env=dict(os.environ, PYTHONPATH=ROOT), stdout=subprocess.PIPE,
                             stderr=slave, timeout=120)
        os.close(slave)
        slave = None
        seen = b""
        while select.select([master], [], [], 1.0)[0]:
            try:
                chunk = os.read(master, 65536)
            except OSError:      # EIO: the terminal's other end is closed
                break
            if not chunk:
                break
            seen += chunk
    finally:
        if slave is not None:
            os.close(slave)
        os.close(master)
    assert run.returncode == 0, seen
    text = seen.decode()
    assert text.startswith("\rreading probe points: ") and "of 0 MB" in text
    assert text.endswith(f"\r{ERASE_LINE}")
    assert (tmp_path / "poses.csv").read_text().startswith("pose,x,y,z,phi,theta,psi")


class GoneTerminal(Terminal):
    """A terminal after a hang-up: every write fails with EIO."""
    def write(self, text):
        raise OSError(5, "Input/output error")


def test_a_terminal_gone_ends_the_progress_line_not_the_read():
    stream, clock = GoneTerminal(), Clock()
    with ReadProgress("probe points", stream=stream, clock=clock) as told:
        clock.now += progress.QUIET_SECONDS + 1
        told(31_000_000, 76_000_000)  # the write fails: no error reaches the reader
        assert not told.enabled
        clock.now += progress.UPDATE_SECONDS + 1
        told(40_000_000, 76_000_000)
