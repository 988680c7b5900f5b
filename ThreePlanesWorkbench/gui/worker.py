"""The one background worker of the panels: a thread running jobs one after the other.

Modelled on FEM's solver task/run split (femsolver/task.py, run.py): a job is
a plain callable ``job(report)`` that does its work and tells the panel what
happens through ``report(kind, payload)``; the worker owns the thread, the
queue, the busy flag and what becomes of an error, so no panel has a thread
of its own. Reports reach the panel's ``on_report(kind, payload)`` in the GUI
thread (a queued connection to a receiver created there), so only the GUI
thread touches widgets. The thread runs while jobs are queued and ends when
the queue is empty (a panel closed or forgotten leaves no thread behind); the
next :meth:`TaskWorker.submit` starts it again.

Kinds the worker itself reports: ``busy`` (job name) before a job, ``idle``
(job name) after it, ``error`` (message) when it raised an expected error
(:data:`EXPECTED_ERRORS`: bad input, a file, a value) or any other exception
(an internal error, said so). A panel's ``on_error(report, name, error)``
may handle an error first (return True), e.g. a motion fault that needs the
controller asked where it stopped, on the worker thread.
"""

import queue
import threading

from PySide import QtCore

from ThreePlanesWorkbench.core.errors import InputError

#: Errors a job may raise for reasons the user can fix; their message is shown as is.
EXPECTED_ERRORS = (InputError, ValueError, OSError)


class _Receiver(QtCore.QObject):
    """Lives in the GUI thread: the worker's reports reach ``on_report`` there."""

    def __init__(self, on_report):
        super().__init__()
        self.on_report = on_report

    @QtCore.Slot(str, object)
    def receive(self, kind, payload):
        self.on_report(kind, payload)


class TaskWorker(QtCore.QThread):
    """Runs submitted jobs in order on one thread; created in the GUI thread."""

    reported = QtCore.Signal(str, object)

    def __init__(self, on_report, on_error=None):
        super().__init__()
        self.jobs = queue.Queue()
        self.busy = False
        self.on_error = on_error
        self._receiver = _Receiver(on_report)
        self.reported.connect(self._receiver.receive, QtCore.Qt.QueuedConnection)
        #: Guards the hand-over between a thread ending on an empty queue and a new job.
        self._lock = threading.Lock()
        self._running = False

    def report(self, kind, payload=None):
        """Send a report to the panel (any thread)."""
        self.reported.emit(kind, payload)

    def submit(self, name, job):
        """Queue ``job(report)`` under ``name`` (shown in its error messages)."""
        with self._lock:
            self.jobs.put((name, job))
            if not self._running:
                self._running = True
                self.wait()  # a thread that found the queue empty ends before it restarts
                self.start()

    def pending(self):
        """A job runs or waits in the queue."""
        return self.busy or not self.jobs.empty()

    def finish(self, timeout_ms=15000):
        """Wait (at most ``timeout_ms``) until the queued jobs have ended."""
        self.wait(timeout_ms)

    def run(self):
        while True:
            with self._lock:
                if self.jobs.empty():
                    self._running = False
                    return
                self.busy = True  # before the queue is empty: pending() never misses the job
                name, job = self.jobs.get()
            self.report("busy", name)
            try:
                job(self.report)
            except Exception as error:  # a dead worker would freeze the panel
                self._failed(name, error)
            finally:
                self.busy = False
                self.report("idle", name)

    def _failed(self, name, error):
        try:
            if self.on_error is not None and self.on_error(self.report, name, error):
                return
        except Exception as inner:  # reporting must not kill the worker
            error = inner
        if isinstance(error, EXPECTED_ERRORS):
            self.report("error", f"{name}: {error}")
        else:
            self.report("error", f"{name}: internal error {type(error).__name__}: {error}; "
                                 f"please report it")
