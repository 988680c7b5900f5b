"""Ending signals stop the robot as Ctrl-C does: SIGINT, SIGTERM (``timeout``, service
managers) and SIGHUP (a closed terminal or SSH link) raise ``core.errors.Interrupted``
in the main thread while a driving command runs.
"""

import contextlib
import signal

from ThreePlanesWorkbench.core.errors import Interrupted


#: The signals that end a driving command as Ctrl-C does (a closed terminal sends SIGHUP).
ENDING_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class StopOnSignals:
    """While active, SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted` in the main
    thread, so that the robot is stopped (``move_and_wait``, ``_drive``) and a session
    journals it, exactly as on Ctrl-C. Only the first signal raises: later ones must
    not break off the stop being sent. A signal inherited as ignored (``nohup``,
    a background job's SIGINT) stays ignored. The previous handlers come back on exit."""

    #: What else an ending signal calls first (``calling``): a running session's stop.
    on_signal = []

    @classmethod
    @contextlib.contextmanager
    def calling(cls, stop):
        """While in the block, an ending signal calls ``stop(name)`` before it raises."""
        cls.on_signal.append(stop)
        try:
            yield
        finally:
            cls.on_signal.remove(stop)

    def __enter__(self):
        self.previous = {}
        self.raised = False
        for sig in ENDING_SIGNALS:
            if signal.getsignal(sig) is not signal.SIG_IGN:
                self.previous[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, frame):
        if self.raised:
            return
        self.raised = True
        name = signal.Signals(signum).name
        for stop in list(self.on_signal):
            stop(name)
        raise Interrupted(signum, name)

    def __exit__(self, *exc):
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)
        return False
