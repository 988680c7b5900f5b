"""The controller interface a drive calls, whatever the dialect (a dry run implements it too).

A :class:`Controller` drives the six motors of the robot to absolute
displacements ``h`` (mm from home, link 1 first). Link ``i`` is driven by the
controller axis ``link_axes[i]``; by default link i is on the i-th axis of
``axis_names`` (grbl: ``XYZABC`` or ``XYZUVW``; PI GCS: ``1``..``6``).

Every wait has a timeout (:func:`move_timeout` gives a move's). Every problem
the controller reports, or fails to report, raises a
:class:`~.faults.MotionFault`; :meth:`Controller.move_and_wait` then stops the
robot (feed hold / halt) before re-raising, whenever the link is still alive,
and records on the fault whether the stop was sent (``fault.stop_sent``).
Nothing is ever left moving blind. Controllers talk over a
:class:`~.serial_link.SerialLink`, whose traffic log keeps every line.

Dialects: :mod:`.grbl` (the default, grbl-1.1-style G-code) and :mod:`.gcs`
(PI GCS) subclass :class:`Controller`; :func:`.dialects.open_controller`
builds one on a pyserial port or URL (``tpsim://`` is registered by the
package's ``__init__``). :class:`DryRunController` sends nothing and prints
what a controller of a dialect would be sent.
"""

import sys

import numpy as np

from ThreePlanesWorkbench.core.errors import quoted
from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.motion.faults import MotionFault


class Controller:
    """Dialect-neutral motion controller of the six tracks.

    Subclasses implement :meth:`connect`, :meth:`send_move`, :meth:`wait_idle`,
    :meth:`position`, :meth:`stop`, :meth:`home_cycle`, :meth:`clear_alarm`
    and :meth:`command_lines` (the exact lines of a move, used by dry runs).

    Parameters
    ----------
    link : SerialLink or None
        None only for dry runs (:class:`DryRunController`).
    axis_names : sequence of str
        The controller's axes in the order it reports positions.
    link_axes : sequence of str, optional
        Axis of link 1..6 (default: ``axis_names`` in order).
    reply_timeout : float
        Seconds to wait for any reply.
    poll_interval : float
        Seconds between status polls while moving.

    ``on_position``, when set to a callable, receives the displacements h (6,)
    mm read back at every poll of :meth:`wait_idle`: where the robot is during a
    move (a GUI's readouts). It runs on the thread that waits, and must not raise.
    """

    dialect = None
    default_axes = None
    on_position = None
    #: Axis rates (6,) mm/min the controller caps each link at, when it says (grbl $110-).
    max_rates = None

    def __init__(self, link, axis_names=None, link_axes=None, reply_timeout=2.0,
                 poll_interval=0.05):
        self.link = link
        self.axis_names = list(axis_names or self.default_axes)
        if len(self.axis_names) < LINKS or len(set(self.axis_names)) != len(self.axis_names):
            raise ValueError(f"need {LINKS} distinct axis names, got "
                             f"{quoted(''.join(map(str, self.axis_names)))}")
        self.link_axes = list(link_axes or self.axis_names[:LINKS])
        unknown = [a for a in self.link_axes if a not in self.axis_names]
        if len(self.link_axes) != LINKS or len(set(self.link_axes)) != LINKS or unknown:
            raise ValueError(f"link axes must be {LINKS} distinct names among "
                             f"{''.join(self.axis_names)}, got "
                             f"{quoted(''.join(map(str, self.link_axes)))}")
        self.reply_timeout = float(reply_timeout)
        self.poll_interval = float(poll_interval)
        # index into the controller's reported axes of each link
        self._link_index = [self.axis_names.index(a) for a in self.link_axes]

    @property
    def log(self):
        return self.link.log

    # The controller's axis vector <-> link displacements h (6,).
    def axes_to_links(self, axis_values):
        values = np.asarray(axis_values, dtype=float)
        return values[self._link_index]

    # -- to implement ------------------------------------------------------------------
    def connect(self, allow_alarm=False):
        """Handshake; raise :class:`~.faults.ControllerStateError` when the controller
        is locked (unless ``allow_alarm``: to home or unlock it)."""
        raise NotImplementedError

    def check_setup(self, stroke=None, moving=True):
        """Refuse, before any move, a controller set up so that moves would be wrong
        (grbl: :meth:`~.grbl.GrblController.check_setup`); ``stroke`` (6, 2) mm."""

    def command_lines(self, h, feed):
        """The lines a move to ``h`` (mm) at ``feed`` (mm/min) sends, in order."""
        raise NotImplementedError

    def send_move(self, h, feed):
        """Send an absolute move of all six links; return once the controller accepted it."""
        raise NotImplementedError

    def wait_idle(self, target, timeout):
        """Wait until the motion ended at ``target``; return the read-back h (6,)."""
        raise NotImplementedError

    def position(self):
        """Current motor displacements h (6,), mm."""
        raise NotImplementedError

    def stop(self):
        """Stop any motion at once (feed hold / halt). Return True when it was sent."""
        raise NotImplementedError

    def home_cycle(self, timeout, progress=None):
        """Run the controller's own referencing cycle (grbl ``$H``, GCS ``FRF``);
        ``progress(state, h)`` is told how it goes (as often as the dialect can)."""
        raise NotImplementedError

    def clear_alarm(self):
        """Unlock after an alarm (grbl ``$X``, GCS ``ERR?`` read-out)."""
        raise NotImplementedError

    # -- common ------------------------------------------------------------------------
    def move_and_wait(self, h, feed, timeout):
        """Move to ``h`` and wait until idle there; return the read-back h (6,).

        On any :class:`MotionFault` the robot is stopped (when the link is alive)
        and the fault re-raised with ``stop_sent`` set accordingly.
        """
        h = np.asarray(h, dtype=float).reshape(LINKS)
        try:
            self.send_move(h, feed)
            return self.wait_idle(h, timeout)
        except MotionFault as fault:
            fault.stop_sent = self.safe_stop(str(fault.message))
            raise
        except KeyboardInterrupt as interrupt:
            # Ctrl-C, SIGTERM or SIGHUP (core.errors.Interrupted) or a GUI thread interrupt
            # while the axes may move: stop them first, and say so to whoever catches it.
            interrupt.stop_sent = self.safe_stop(str(interrupt) or "interrupted by the user")
            raise

    def safe_stop(self, reason):
        """Try to stop; never raise. Return True when a stop went out on a live link."""
        if self.link is None:
            return False
        if not self.link.alive:
            self.link.log.note(f"cannot stop, the link is down ({reason})")
            return False
        self.link.log.note(f"stopping after: {reason}")
        try:
            return bool(self.stop())
        except MotionFault:
            return False

    def close(self):
        if self.link is not None:
            self.link.close()


def move_timeout(h_from, h_to, feed, margin=5.0, factor=2.0, max_rates=None):
    """A generous deadline (s) for a move: ``factor`` x the nominal time at ``feed`` + margin.

    The nominal time is the Euclidean length of the joint-space move at ``feed``
    (mm/min), which is how grbl interpolates all axes of one G1 line, or longer
    when an axis would exceed its maximum rate ``max_rates`` (6,) mm/min (the
    controller then slows the whole move down).
    """
    delta = np.abs(np.asarray(h_to, float) - np.asarray(h_from, float))
    nominal = float(np.linalg.norm(delta)) / (feed / 60.0)
    if max_rates is not None:
        nominal = max(nominal, float(np.max(delta / (np.asarray(max_rates, float) / 60.0))))
    return factor * nominal + margin


class DryRunController(Controller):
    """Sends nothing: prints the lines a real controller of ``dialect`` would receive."""

    def __init__(self, dialect_class, out=None, **kwargs):
        self._real = dialect_class(None, **kwargs)
        self.dialect = self._real.dialect
        super().__init__(None, axis_names=self._real.axis_names,
                         link_axes=self._real.link_axes)
        self.out = out or sys.stdout
        self._h = np.zeros(LINKS)

    def _say(self, text):
        print(f"would send: {text}", file=self.out)

    def connect(self, allow_alarm=False):
        for line in self._real.connect_lines():
            self._say(line)

    def command_lines(self, h, feed):
        return self._real.command_lines(h, feed)

    def send_move(self, h, feed):
        for line in self.command_lines(h, feed):
            self._say(line)

    def wait_idle(self, target, timeout):
        self._say(f"(poll until idle, at most {timeout:.1f} s)")
        self._h = np.asarray(target, dtype=float).copy()
        return self._h.copy()

    def position(self):
        return self._h.copy()

    def stop(self):
        return False

    def home_cycle(self, timeout, progress=None):
        for line in self._real.home_lines():
            self._say(line)
        self._h = np.zeros(LINKS)

    def clear_alarm(self):
        self._say(self._real.clear_alarm_line())

    def close(self):
        pass
