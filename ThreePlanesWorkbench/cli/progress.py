"""Progress of a long read on the terminal: one line on stderr, rewritten in place.

The rule (README, "Command line"): a command that reads its input files for
more than :data:`QUIET_SECONDS` shows ``reading probe points: 41% (31 of 76 MB)``
on stderr, updated every :data:`UPDATE_SECONDS`, and erases it when the read is
done; only when stderr is a terminal, so that logs, pipes and the one error line
of a refused input stay as they were.
"""

import sys
import time

#: Seconds a read runs before its progress shows: a quick command prints nothing.
QUIET_SECONDS = 1.5
#: Seconds between two updates of the progress line.
UPDATE_SECONDS = 0.25
#: Erases from the cursor to the end of the line (ANSI, as every terminal takes it).
ERASE_LINE = "\033[K"


class ReadProgress:
    """``progress(bytes read, total bytes or None)`` for ``formats.load.read_points``
    and the table readers, shown as above; a context manager that erases the line.

    ``stream`` (default ``sys.stderr``) and ``clock`` (seconds) are for tests.
    """

    def __init__(self, what, stream=None, clock=time.monotonic):
        self.what = what
        self.stream = sys.stderr if stream is None else stream
        self.clock = clock
        self.started = clock()
        self.shown = None                 # when the line was last written
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = bool(isatty and isatty())

    def __call__(self, done, total):
        if not self.enabled:
            return
        now = self.clock()
        if now - self.started < QUIET_SECONDS or (
                self.shown is not None and now - self.shown < UPDATE_SECONDS):
            return
        self.shown = now
        megabytes = f"{done / 1e6:.0f}"
        if total:
            text = f"{min(done / total, 1.0):.0%} ({megabytes} of {total / 1e6:.0f} MB)"
        else:
            text = f"{megabytes} MB"
        self._write(f"\rreading {self.what}: {text}{ERASE_LINE}")

    def _write(self, text):
        """Write to the terminal; a terminal gone (EIO after a hang-up) ends the progress
        line, not the read, whose errors must name the input, not the terminal."""
        try:
            self.stream.write(text)
            self.stream.flush()
        except OSError:
            self.enabled = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.shown is not None and self.enabled:
            self._write(f"\r{ERASE_LINE}")
        return False
