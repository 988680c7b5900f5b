"""Drive the robot: move, home, stop it, and run a journaled session.

The one driving loop of the command line (``robot move|home|session``) and of
the Drive the robot panel; each is a thin caller that parses its input, calls
these and shows what they return. The controller they drive is connected by
:mod:`.connection`; where a session's points come from is :mod:`.cmm_source`'s.

- :func:`move_to`: one move, its strokes and path checked first, waited for;
  :func:`home_cycle`: the controller's own homing cycle;
- :func:`stop_now`: the stop of a STOP button or an ending signal, from any
  thread (grbl: the real-time feed hold while another thread polls the move).
- :func:`start_journal` / :func:`resume_journal`: a new journal (the origin the
  moves are made from and the controller's identity kept for resume), or one
  reopened to go on with (:func:`journal_origin`: from the origin it keeps;
  :func:`paused_since`: when it paused); :func:`dry_run_session`: a plan gone
  through with nothing sent.
- :class:`DriveSession`: runs the pending poses of a journal pose by pose
  (drive, read back, measure or wait for the caller's points, record), with
  callbacks for progress, moves, poses reached and recorded; :meth:`~DriveSession.pause`
  (finish the pose in progress, then wait) and :meth:`~DriveSession.stop` (halt
  now) are thread-safe. :meth:`~DriveSession.run` returns a :class:`DriveResult`:
  what ended the run (all done, paused, waiting for points, stopped, a fault), the
  position read back after a stop or fault, and the run's diagnostics.

The robot's safety (strokes, paths) is :mod:`ThreePlanesWorkbench.motion.safety`'s,
the session's plan :mod:`~ThreePlanesWorkbench.motion.session_plan`'s, the journal's
format :mod:`~ThreePlanesWorkbench.motion.journal`'s and each pose driven and the
position a resume trusts :mod:`~ThreePlanesWorkbench.motion.session`'s.
"""

import datetime
import threading
from dataclasses import dataclass, field

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.motion.controller import move_timeout
from ThreePlanesWorkbench.motion.grbl import GrblController
from ThreePlanesWorkbench.motion.journal import Journal, timestamp
from ThreePlanesWorkbench.motion.safety import check_path, check_paths
from ThreePlanesWorkbench.motion.session import MeasurementSession, SessionPaused


# -- moves ---------------------------------------------------------------------------------
#: Seconds a homing cycle may take.
HOME_TIMEOUT_S = 120.0


def stop_now(controller, reason, busy):
    """Stop the robot at once (any thread); True when a stop went out on a live link.

    ``busy``: another thread is driving the controller (a job polling its move, or
    measuring between two). grbl then gets the real-time feed hold ``!`` alone, which
    needs no reply (``GrblController.feed_hold``): a polling thread sees the hold, ends
    the move as a fault and completes the stop (``move_and_wait``), then asks where
    the axes rest; a hold that came between moves (grbl holds from Idle too, and then
    takes no command) is completed by the next command, on the thread that sends it.
    Other dialects get their stop command. Not ``busy``: the whole stop of the
    dialect, here. Raises MotionFault when the link refuses the write.
    """
    if controller is None:
        return False
    if controller.link is not None and not controller.link.alive:
        return False
    if busy and isinstance(controller, GrblController):
        controller.feed_hold(f"feed hold, {reason}")
        return True
    return bool(controller.stop())


def move_to(controller, target, feed, timeout=None, start=None, params=None, limits=None,
            what="the move"):
    """Move to the displacements ``target`` (6,) mm and wait until idle there; return
    the displacements read back (6,) mm.

    Checked before anything is sent (MoveRefused): within the strokes of ``limits``
    and, with ``params``, the whole path from ``start`` (the controller's position
    when None) within reach (``check_path``). ``feed`` mm/min; ``timeout`` seconds
    (default twice the move's time at the feed + 5 s). On a fault the robot is
    stopped (``move_and_wait``) and the MotionFault raised.
    """
    start = controller.position() if start is None else np.asarray(start, dtype=float)
    target = np.asarray(target, dtype=float)
    if limits is not None:
        limits.check(target, what)
    if params is not None:
        check_path(params, start, target, what=what)
    return controller.move_and_wait(target, feed,
                                    timeout or move_timeout(start, target, feed))


def home_cycle(controller, timeout=None, progress=None):
    """Run the controller's own homing / referencing cycle (grbl ``$H``, GCS ``FRF``)
    and return where it ends, read back (6,) mm. ``timeout`` seconds (default
    :data:`HOME_TIMEOUT_S`); ``progress(state, h)`` is told how it goes."""
    controller.home_cycle(timeout or HOME_TIMEOUT_S, progress=progress)
    return controller.position()


# -- the journal ---------------------------------------------------------------------------
def start_journal(path, header, controller):
    """Create the journal ``path`` of the session ``header`` (``plan_session``) once
    connected: the origin the moves are made from and the controller's identity go
    into its options, for resume to check against."""
    origin = getattr(controller, "origin", None)
    header["options"]["origin"] = origin.tolist() if origin is not None and \
        getattr(controller, "origin_given", False) else None
    identity = getattr(controller, "identity", None)
    if callable(identity):  # grbl's settings; a PI controller's identity is its *IDN? text
        header["options"]["controller"] = identity()
    return Journal.create(path, header)


def resume_journal(journal, controller):
    """Take ``journal`` to go on with on ``controller``: refused when the controller is
    not the one the session started with (``check_same``) or another session runs the
    journal; journals the resume."""
    if hasattr(controller, "check_same"):
        controller.check_same(journal.header.get("options", {}).get("controller"))
    journal.lock()  # before the first append: one running session per journal
    journal.append({"record": "resume", "time": timestamp()})
    return journal


def journal_origin(journal, given=None, what="the origin given", remedy="leave it out"):
    """The origin (6,) mm a resumed session's moves are made from: the journal's when it
    keeps one, else ``given`` (None, ``"here"`` or (6,) mm). A ``given`` origin that
    differs from the journal's (``"here"`` always may) is refused (InputError naming
    ``what`` and saying ``remedy``): the session's recorded positions are from its own."""
    kept = journal.header.get("options", {}).get("origin")
    if kept is None:
        return given
    kept = np.asarray(kept, dtype=float)
    if given is not None and (isinstance(given, str) or not np.allclose(given, kept)):
        raise InputError(f"{what} differs from the session's origin "
                         f"{','.join(f'{v:g}' for v in kept)}: {remedy}", file=journal.path)
    return kept


def paused_since(journal):
    """When the session paused on its last fault (POSIX seconds), or None (its last
    record is a pose, or nothing was driven). A CMM file written after that is new to
    it (the pending pose measured again); after a crash, files there are old."""
    last = next((r for r in reversed(journal.records) if r["record"] in ("fault", "pose")),
                None)
    if last is None or last["record"] != "fault" or not last.get("time"):
        return None
    return datetime.datetime.fromisoformat(last["time"]).timestamp()


def dry_run_session(header, controller, feed=None, timeout=None, paths_checked=False,
                    on_move=None, on_reached=None):
    """Go through a session's plan (``header``: a journal's, or the pending part of
    it) on a ``controller.DryRunController``: nothing is sent, nothing journaled, every
    move told as the real run would make it. Returns how many poses were checked.

    ``paths_checked``: the moves of the plan, from home, were path-checked already
    (``plan_session``); otherwise they are here, all at once (MoveRefused). ``feed``
    mm/min, capped by the plan's maximum; ``timeout`` seconds per move.
    ``on_move(pose, target, h)`` before each move (pose vector mm/deg,
    displacements mm), ``on_reached(pose)`` where the points would be taken.
    """
    params = RobotParameters.from_dict(header["params"])
    feed = min(feed or header["max_feed"], header["max_feed"])
    targets = np.array([entry["h"] for entry in header["plan"]], dtype=float).reshape(-1, 6)
    starts = np.vstack([np.zeros((1, 6)), targets[:-1]])
    if not paths_checked:
        check_paths(params, starts, targets,
                    whats=[f"the move to pose {entry['pose']}" for entry in header["plan"]])
    controller.connect()
    for entry, h_prev, h in zip(header["plan"], starts, targets):
        if on_move:
            on_move(entry["pose"], np.asarray(entry["target"], dtype=float), h)
        controller.send_move(h, feed)
        controller.wait_idle(h, timeout or move_timeout(h_prev, h, feed))
        if on_reached:
            on_reached(entry["pose"])
    return len(header["plan"])


# -- the session ---------------------------------------------------------------------------
#: What ended a run (:attr:`DriveResult.state`).
DONE, PAUSED, WAITING, STOPPED, FAULT = "done", "paused", "waiting", "stopped", "fault"


@dataclass
class DriveResult:
    """What a :meth:`DriveSession.run` did and why it ended.

    ``state``: :data:`DONE` (every planned pose recorded), :data:`PAUSED` (a pause
    was asked for: the pose in progress was finished), :data:`WAITING` (the robot
    stands at ``pose`` and waits for its points: :meth:`DriveSession.give_points`),
    :data:`STOPPED` (a stop halted the robot during ``pose``, not recorded) or
    :data:`FAULT` (the controller, the link or the points failed at ``pose``; the
    robot was stopped). After a stop or a fault, ``paused`` is the
    :class:`~ThreePlanesWorkbench.motion.session.SessionPaused` (the fault journaled)
    and ``h_known`` where the robot rests, read back (6,) mm, or None when unknown
    (link lost, controller reset). ``recorded``: poses recorded by this run;
    ``done`` of ``total``: recorded in the journal.
    """

    state: str
    journal: str
    recorded: int
    done: int
    total: int
    pose: int = None
    paused: SessionPaused = None
    h_known: np.ndarray = None
    stop_reason: str = None
    diagnostics: Diagnostics = field(default_factory=Diagnostics)

    @property
    def fault(self):
        return None if self.paused is None else self.paused.fault

    def message(self):
        """The end of the run in plain words, for a status line."""
        if self.state == DONE:
            return f"All {self.total} poses recorded in {self.journal}."
        if self.state == PAUSED:
            return f"Paused after pose {self.pose}."
        if self.state == WAITING:
            return (f"Pose {self.pose} reached: measure it with the CMM, then give its probe "
                    f"points file.")
        if self.state == STOPPED:
            where = ("position unknown (the link or the controller lost it)"
                     if self.h_known is None else "position read back")
            return (f"Stopped during pose {self.pose} ({self.stop_reason}): motion halted, "
                    f"{where}; pose {self.pose} is not recorded. Resume drives it again.")
        return f"Paused at pose {self.pose}: {self.fault}. Fix the cause, then Resume."


class DriveSession:
    """Runs the pending poses of a journal (see the module docstring).

    Parameters
    ----------
    journal : motion.journal.Journal
        Locked for this session until :meth:`close`.
    controller : motion.controller.Controller
        Connected.
    source : motion.cmm source or None
        ``acquire(planned, h_read) -> Measurements``; None: the run stops at each
        pose reached (:data:`WAITING`) and the caller gives its points.
    feed : float, optional
        mm/min, capped by the journal's maximum feed.
    timeout : float, optional
        Seconds per move (default from the move and the feed).
    diagnostics : core.diagnostics.Diagnostics, optional
        The task's diagnostics, which each result carries: give the same list to
        :func:`.connection.connect_controller` and the points source (the command line does).
    """

    def __init__(self, journal, controller, source=None, feed=None, timeout=None,
                 diagnostics=None):
        self.session = MeasurementSession(journal, controller, source, feed=feed,
                                          timeout=timeout)
        self.journal = journal
        self.diagnostics = Diagnostics() if diagnostics is None else diagnostics
        self.waiting = None          # (planned pose, h read back) waiting for its points
        # Re-entrant: on the command line the signal handler calls stop() on the thread
        # that may be inside run()'s own short locked blocks.
        self._lock = threading.RLock()
        self._runner = None          # the thread in run(), or None
        self._stop_reason = None

    # -- what the interfaces read and set ---------------------------------------------------
    @property
    def controller(self):
        return self.session.controller

    @property
    def source(self):
        return self.session.source

    @source.setter
    def source(self, source):
        self.session.source = source

    @property
    def state(self):
        """``ready``, ``moving``, ``measuring``, ``paused`` or ``done`` (the session's)."""
        return self.session.state

    def mark_paused(self):
        """A run that could not start (the CMM refused it) waits for the next one."""
        self.session.state = "paused"

    @property
    def last_fault(self):
        return self.session.last_fault

    @property
    def running(self):
        return self._runner is not None

    def _result(self, state, recorded, pose=None, paused=None, h_known=None):
        return DriveResult(state, self.journal.path, recorded, len(self.journal.recorded()),
                           len(self.journal.plan()), pose=pose, paused=paused,
                           h_known=h_known, stop_reason=self._stop_reason,
                           diagnostics=self.diagnostics)

    # -- pause and stop (any thread) ------------------------------------------------------
    def pause(self):
        """Finish the pose in progress (moved, measured, recorded), then end the run
        (:data:`PAUSED`); asked between runs, the next run stops after one pose."""
        self.session.request_pause()

    def stop(self, reason="STOP"):
        """Halt the robot now, whatever it does (any thread, a signal handler too).

        From another thread than the run's (a STOP button) the stop goes out at once
        (:func:`stop_now`) and the run ends :data:`STOPPED` once the controller's
        wait has seen it, with the position read back; while a pose is measured (the
        robot at rest) the pose is measured and recorded, the run ends :data:`PAUSED`
        and the stop is completed on its thread (grbl holds from Idle too and would
        take no further command). On the run's own thread (a signal handler
        interrupting it) nothing is written here, mid-exchange: the handler's exception
        (``KeyboardInterrupt``) makes the move stop itself and is journaled as an
        interruption. Between runs the session moves nothing and
        nothing is sent (a caller that jogs or homes may still :func:`stop_now`).
        Returns True when a stop was sent here.
        """
        with self._lock:
            runner = self._runner
            if runner is None:
                return False
            self._stop_reason = reason
        self.session.request_pause()  # a fault fulfils it; a pose ending meanwhile honours it
        if runner == threading.get_ident():
            return False
        return stop_now(self.controller, reason, busy=True)

    # -- the run ----------------------------------------------------------------------------
    def run(self, on_progress=None, on_move=None, on_reached=None, on_recorded=None):
        """Drive, measure and record every pending pose (the caller's thread).

        ``on_progress(fraction, message)`` between steps; ``on_move(pose)`` before each
        move; ``on_reached(pose, h_read)`` once there, with the displacements read back
        (6,) mm; ``on_recorded(pose)`` once the pose is durable in the journal. Returns
        a :class:`DriveResult`. Raises the controller's MotionFault when its setup or
        a resumed position is refused before anything moves (nothing journaled), and
        ``KeyboardInterrupt`` (journaled) when a signal or Ctrl-C ended it.
        """
        with self._lock:
            self._runner = threading.get_ident()
            self._stop_reason = None
        session = self.session
        recorded = 0
        try:
            while True:
                planned = session.next_pose()
                if planned is None:
                    if on_progress:
                        on_progress(1.0, "all poses recorded")
                    return self._result(DONE, recorded)
                total = len(self.journal.plan())
                if on_progress:
                    on_progress(session.progress_fraction(),
                                f"pose {planned.number} "
                                f"({total - len(session.pending()) + 1} of {total}): moving")
                if on_move:
                    on_move(planned.number)
                h_read = session.drive(planned)
                if on_reached:
                    on_reached(planned.number, h_read)
                if session.source is None:
                    self.waiting = (planned, h_read)
                    return self._result(WAITING, recorded, pose=planned.number)
                if on_progress:
                    on_progress(session.progress_fraction(),
                                f"pose {planned.number}: measuring")
                session.record(planned, h_read, session.measure(planned, h_read))
                recorded += 1
                if on_recorded:
                    on_recorded(planned.number)
                if session.take_pause_request():
                    return self._result(PAUSED, recorded, pose=planned.number)
        except SessionPaused as paused:
            return self._paused(paused, recorded)
        finally:
            # A stop that came while no move was polled (measuring, recording) left grbl
            # holding from Idle, taking no command: complete it here, on the run's thread,
            # so that the controller is left ready for the next run, move or connection.
            if getattr(self.controller, "hold_pending", False):
                self.controller.safe_stop(self._stop_reason or "a feed hold sent alone")
            with self._lock:
                self._runner = None

    def _paused(self, paused, recorded):
        fault = next((r for r in reversed(self.journal.records) if r["record"] == "fault"),
                     None)
        h_known = None if fault is None or fault.get("h_known") is None else \
            np.asarray(fault["h_known"], dtype=float)
        state = STOPPED if self._stop_reason is not None else FAULT
        return self._result(state, recorded, pose=paused.pose, paused=paused, h_known=h_known)

    def give_points(self, measurements):
        """Record the pose the run waits for (:data:`WAITING`) with ``measurements``.

        True when a pause was asked for meanwhile (the caller stays paused), False
        when the next :meth:`run` may go on. InputError, the session still waiting,
        when the points are refused (a plane missing, too few points, other poses).
        """
        if self.waiting is None:
            raise InputError("no pose is waiting for its points: run the session first")
        planned, h_read = self.waiting
        try:
            self.session.record(planned, h_read, measurements)
        except SessionPaused as paused:
            # journaled as a fault; the same pose takes corrected points
            raise paused.fault from None
        self.waiting = None
        return self.session.take_pause_request()

    def check_position(self, confirm=False):
        """Before a resumed session moves: refuse (PositionLost) a position a reset or
        power loss may have lost, unless ``confirm`` (the user checked it; journaled)."""
        return self.session.check_position(confirm=confirm)

    def reconnect(self, controller):
        """Go on with a (re)connected controller after a fault or a stop."""
        self.waiting = None
        self.session.reconnect(controller)

    def close(self):
        """Release the journal for another session (the controller stays the caller's)."""
        self.session.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


__all__ = ["DONE", "HOME_TIMEOUT_S", "DriveResult", "DriveSession", "FAULT", "PAUSED",
           "STOPPED", "WAITING", "dry_run_session", "home_cycle", "journal_origin", "move_to",
           "paused_since", "resume_journal", "start_journal", "stop_now"]
