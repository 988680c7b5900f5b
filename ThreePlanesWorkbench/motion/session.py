"""Measurement session: drive the robot through a journal's planned poses and record each one.

For each planned pose (paper II.B, IV.B), planned and checked before the first
move by :func:`.session_plan.plan_session`: the robot is driven (each move's
strokes and path checked again from where it stands, :mod:`.safety`), the
controller polled until idle, the position read back, the probe points taken
from a points source (:mod:`.cmm`: live CMM, watched folder, typed or imported,
or the digital twin) and the pose recorded in the session's :mod:`.journal`.

Before a resumed session moves, :meth:`MeasurementSession.check_position`
compares the controller's position with the journal's last known one (or the
target of the move in flight): after a reset or power loss a controller reports
0 wherever the axes are, and resume refuses until the robot is homed again or
the user confirms the position.

Driving a session (the GUI's step API)
--------------------------------------
::

    journal = Journal.create(path, plan_session(params, numbers, poses, limits))
    session = MeasurementSession(journal, controller, source)   # locks the journal
    while (planned := session.next_pose()) is not None:
        h_read = session.drive(planned)              # raises SessionPaused on a fault
        points = session.measure(planned, h_read)    # or points typed in the GUI
        session.record(planned, h_read, points)      # or session.record_points(points)
        if session.take_pause_request():             # Pause pressed meanwhile
            break

or ``session.run(progress=callback)`` for the whole loop. ``progress(fraction,
message)`` is called between steps and may raise to cancel;
:meth:`MeasurementSession.request_pause` (thread-safe) makes :meth:`run`
return after the current pose. On a fault the robot is stopped (feed hold /
halt when the link is alive), the fault journaled, :attr:`state` becomes
``"paused"`` and :class:`SessionPaused` is raised. To go on: fix the cause,
``session.reconnect(new_controller)`` (or the same one), then ``run()`` again;
the pose in flight is driven again from the start. ``session.close()``
releases the journal's lock (one running session per journal).
"""

import threading
from dataclasses import replace

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints
from ThreePlanesWorkbench.motion.controller import move_timeout
from ThreePlanesWorkbench.motion.faults import ConnectionLost, ControllerStateError, MotionFault
from ThreePlanesWorkbench.motion.journal import planes_record, timestamp
from ThreePlanesWorkbench.motion.safety import MoveRefused, check_path, displacements_for_poses
from ThreePlanesWorkbench.engine.identify.model_kinematics import models_of


class PositionLost(ControllerStateError):
    """Resume refused: the controller's position cannot be trusted (reset, power loss)."""

    kind = "position"


class SessionPaused(Exception):
    """The session stopped on a fault; the robot was stopped and the fault journaled."""

    def __init__(self, pose, fault):
        self.pose = pose
        self.fault = fault
        super().__init__(f"session paused at pose {pose}: {fault}")


def _last_known_position(journal):
    """``(h, in_flight, lost)``: where the journal last knew the robot to be (6,) mm or
    None, the target of the move sent after that (or None), and the fault record after
    which the controller's position is in doubt (or None). After such a fault (link
    lost, controller reset, a position-losing alarm) ``h`` and ``in_flight`` are the
    start and target of the move it interrupted, when journaled: a controller that
    kept its position is at one of them. ``(None, None, None)``: nothing driven yet."""
    lost = None
    for record in reversed(journal.records):
        kind = record["record"]
        if kind == "pose":
            return (None if lost else np.array(record["h_read"], float)), None, lost
        if kind == "move":
            return np.array(record["from"], float), np.array(record["h"], float), lost
        if kind == "resume" and lost is None:
            for key in ("confirmed_position", "h"):
                if record.get(key) is not None:
                    return np.array(record[key], float), None, None
        if kind == "fault" and lost is None:
            if record.get("h_known") is not None:
                return np.array(record["h_known"], float), None, None
            if "h_known" in record or record.get("kind") in ("connection", "timeout"):
                lost = record
    return None, None, lost


def _drive_state(journal):
    """``(commanded, up)``: the last commanded displacements (6,) mm and the directions of
    the motors' last motions (6,) (1, 0, NaN unknown) the journal knows of, for a drive
    model's inverse, or ``(None, None)`` when unknown (after a fault, or a journal without
    directions). A new session starts from home reached moving negative; a re-homing
    puts it there again."""
    state = (np.zeros(6), np.zeros(6))
    move = None
    for record in journal.records:
        kind = record["record"]
        if kind == "move":
            move = record
        elif kind == "pose" and move is not None:
            up = move.get("up")
            state = (None, None) if up is None else (
                np.array(move["h"], float),
                np.array([np.nan if v is None else v for v in up], float))
            move = None
        elif kind == "fault":
            state, move = (None, None), None
        elif kind == "resume" and record.get("homed"):
            state, move = (np.zeros(6), np.zeros(6)), None
    return state


class MeasurementSession:
    """Runs a journaled session pose by pose (see the module docstring).

    Parameters
    ----------
    journal : Journal
    controller : controller.Controller
        Connected; a :class:`~.controller.DryRunController` for dry runs.
    source : cmm points source or None
        ``source.acquire(planned, h_read) -> Measurements``; None when the caller
        passes the points to :meth:`record` itself (GUI).
    feed : float, optional
        mm/min, capped by the journal's maximum feed.
    timeout : float, optional
        Seconds per move; default from the move length and feed (:func:`~.controller.move_timeout`).
    """

    def __init__(self, journal, controller, source=None, feed=None, timeout=None):
        journal.lock()
        self.journal = journal
        self.controller = controller
        self.source = source
        self.params = journal.params()
        self.limits = journal.limits()
        self.feed = self.limits.feed(feed)
        self.timeout = timeout
        self.state = "ready"
        self.last_fault = None
        self._pause = threading.Event()
        self._position = None
        self._driven = None
        self._extras = None
        self._checked = False  # controller setup and position checked since (re)connecting
        try:
            self._drive_model = models_of(self.params)[0]
        except ValueError as exc:
            raise InputError(f"the parameters' models cannot be used: {exc}",
                             file=journal.path) from None

    # -- step API --------------------------------------------------------------------------
    def pending(self):
        """Planned poses not recorded yet, in plan order."""
        done = self.journal.recorded()
        return [p for p in self.journal.plan() if p.number not in done]

    def progress_fraction(self):
        plan = self.journal.plan()
        return (len(plan) - len(self.pending())) / len(plan) if plan else 1.0

    def next_pose(self):
        pending = self.pending()
        if not pending:
            self.state = "done"
            return None
        return pending[0]

    def _position_after(self, fault):
        """Where the robot stopped after ``fault`` (6,) mm, or None when the controller's
        position is lost or unreadable (link lost, controller reset, position-losing alarm)."""
        if isinstance(fault, ConnectionLost) or getattr(fault, "position_lost", False):
            return None
        try:
            return np.asarray(self.controller.position(), dtype=float)
        except MotionFault:
            return None

    def _fault(self, planned, fault, h_known):
        self.state = "paused"
        self.last_fault = fault
        # A fault pauses the session: a pause asked for before it (the GUI's STOP asks for
        # one and sends the feed hold that makes this fault) is fulfilled by it. Left set,
        # it would stop the next run() after a single pose.
        self._pause.clear()
        self.journal.append({"record": "fault", "pose": planned.number,
                             "kind": getattr(fault, "kind", "refused"), "message": str(fault),
                             "stop_sent": bool(getattr(fault, "stop_sent", False)),
                             "h_known": None if h_known is None else
                             np.asarray(h_known, float).tolist(),
                             "time": timestamp()})
        raise SessionPaused(planned.number, fault) from fault

    def drive(self, planned):
        """Check, move to the pose, wait for idle; return the read-back displacements (6,).

        The first move after connecting checks the controller's setup for the strokes
        and, for a resumed journal, its position (:meth:`check_position`): a refusal
        raises the controller's fault (ControllerSetupError, PositionLost) before
        anything moves, and journals nothing."""
        if not self._checked:
            self.controller.check_setup(self.limits.stroke)
            self.check_position()
        self.state = "moving"
        start = None
        try:
            start = self.controller.position() if self._position is None else self._position
            planned, up = self._commands_from(planned, start)
            self.limits.check(planned.h, f"pose {planned.number}")
            check_path(self.params, start, planned.h, what=f"the move to pose {planned.number}")
            timeout = self.timeout or move_timeout(start, planned.h, self.feed,
                                                   max_rates=self.controller.max_rates)
            move = {"record": "move", "pose": planned.number,
                    "from": np.asarray(start, float).tolist(),
                    "h": planned.h.tolist(), "time": timestamp()}
            if up is not None:
                move["up"] = [None if np.isnan(v) else float(v) for v in up]
            self.journal.append(move)
            h_read = self.controller.move_and_wait(planned.h, self.feed, timeout)
        except MoveRefused as fault:  # nothing moved: the robot is where it was
            self._driven = None
            self._fault(planned, fault, start)
        except MotionFault as fault:
            self._position = None
            self._driven = None
            self._fault(planned, fault, self._position_after(fault))
        except KeyboardInterrupt as interrupt:
            # the controller has been stopped by move_and_wait; keep the journal's story
            # (Ctrl-C, or SIGTERM/SIGHUP as core.errors.Interrupted: named)
            self._position = None
            self.state = "paused"
            self._pause.clear()  # fulfilled by this stop, as in _fault
            stop_sent = bool(getattr(interrupt, "stop_sent", False))
            record = {"record": "fault", "pose": planned.number, "kind": "interrupted",
                      "message": str(interrupt) or "interrupted by the user",
                      "stop_sent": stop_sent, "time": timestamp()}
            if stop_sent:
                # the stop waited for the axes to rest part-way, at neither end of the
                # move: where they rest, read back, is what a resume checks against
                h_known = self._position_after(interrupt)
                record["h_known"] = None if h_known is None else h_known.tolist()
            self.journal.append(record)
            raise
        self._position = np.asarray(h_read, dtype=float)
        self._driven = planned
        self.state = "measuring"
        return self._position.copy()

    def _commands_from(self, planned, start):
        """``(planned, up)``: with a drive model, ``planned`` with the commands of the
        model's inverse from where the robot stands (the journal's last commanded
        displacements and directions when the controller is there, else its position with
        the directions unknown) and the directions after the move; the plan's otherwise
        (``up`` None). Raises MoveRefused when the model cannot reach the pose."""
        if self._drive_model is None:
            return planned, None
        commanded, up = _drive_state(self.journal)
        tolerance = getattr(self.controller, "tolerance", 1e-3)
        if commanded is None or not np.all(np.abs(commanded - start) <= tolerance):
            commanded, up = np.asarray(start, float), np.full(6, np.nan)
        h = displacements_for_poses(self.params, planned.target[None], self.limits,
                                    labels=[f"pose {planned.number}"], start=commanded,
                                    up=up)[0]
        after = np.where(h > commanded, 1.0, np.where(h < commanded, 0.0, up))
        return replace(planned, h=h), after

    def measure(self, planned, h_read):
        """The probe points of ``planned`` from the session's source (InputError pauses)."""
        self._extras = None
        try:
            points = self.source.acquire(planned, h_read)
        except InputError as exc:
            self._fault(planned, exc, h_read)
        except KeyboardInterrupt as interrupt:
            # the source has stopped its machine (a live CMM: AbortE); the robot stands at
            # h_read. Journal the interruption, as during a move.
            self.state = "paused"
            self._pause.clear()
            self.journal.append({"record": "fault", "pose": planned.number,
                                 "kind": "interrupted",
                                 "message": str(interrupt) or "interrupted by the user",
                                 "stop_sent": bool(getattr(interrupt, "stop_sent", False)),
                                 "h_known": np.asarray(h_read, float).tolist(),
                                 "time": timestamp()})
            raise
        # what a source keeps beside the points (a live CMM: ball centres, radius, tool)
        take = getattr(self.source, "take_journal_extras", None)
        self._extras = take() if take else None
        return points

    def record(self, planned, h_read, measurements):
        """Journal the pose (durable before returning). ``measurements`` may be for any pose
        number: they are renumbered to ``planned.number``."""
        if self._driven is not None and self._driven.number == planned.number:
            planned = self._driven  # its commands, from where the robot stood
        try:
            given = measurements.poses()
            if len(given) > 1:
                # Renumbered, several poses' planes would replace each other silently.
                sources = sorted({p.source for p in measurements.planes if p.source})
                raise InputError(f"pose {planned.number}: the points hold {len(given)} poses "
                                 f"({', '.join(map(str, given[:5]))}"
                                 f"{', ...' if len(given) > 5 else ''}), expected this pose's "
                                 f"alone", file=", ".join(sources) or None)
            renumbered = Measurements([PlanePoints(planned.number, p.label, p.xyz, p.ijk,
                                                   p.lines, p.source, p.fitted, p.compensated,
                                                   p.probe_radius)
                                       for p in measurements.planes])
            planes = planes_record(renumbered, planned.number)
        except InputError as exc:
            self._fault(planned, exc, h_read)
        extras, self._extras = self._extras or {}, None
        for entry in planes:
            entry.update(extras.get(entry["plane"], {}))
        if planned.number in self.journal.recorded():
            raise InputError(f"pose {planned.number} is recorded already", file=self.journal.path)
        self.journal.append({"record": "pose", "pose": planned.number,
                             "target": planned.target.tolist(), "h_commanded": planned.h.tolist(),
                             "h_read": np.asarray(h_read, float).tolist(), "planes": planes,
                             "time": timestamp()})
        self._driven = None
        self.state = "ready"

    def close(self):
        """Release the journal for another session (the controller stays the caller's)."""
        self.journal.unlock()

    def record_points(self, measurements):
        """Record the pose last driven to with ``measurements`` (the GUI's points); after
        points that were refused (session paused), corrected points may follow."""
        if self._driven is None:
            raise InputError("no pose is waiting for its points: drive() to one first")
        self.record(self._driven, self._position, measurements)

    def request_pause(self):
        """Ask :meth:`run` to return after the pose in progress (thread-safe); a request
        made between runs makes the next run stop after one pose. A fault pausing the
        session fulfils the request (it does not outlive the fault)."""
        self._pause.set()

    def take_pause_request(self):
        """True once for a pending :meth:`request_pause`, which it clears; the session is
        then ``paused``. The step API's caller asks this after each :meth:`record` and
        stops there when True."""
        if not self._pause.is_set():
            return False
        self._pause.clear()
        self.state = "paused"
        return True

    def check_position(self, confirm=False):
        """Before a resumed session moves: refuse (:class:`PositionLost`, saying why) when
        the controller's position cannot be trusted, unless the controller is homed (its
        position is referenced again) or ``confirm`` (the user checked the robot is where
        the controller says; journaled). Returns the controller's h (6,).

        Trusted: the journal's last known position; the target of a move in flight; after
        a fault that put the position in doubt (link lost, controller reset, alarm), the
        start or the target of the interrupted move. Never the all-zero machine position
        a reset or power-up reports, after a fault or in place of a move's target."""
        h_now = np.asarray(self.controller.position(), dtype=float)
        self._position = None
        known, in_flight, lost = _last_known_position(self.journal)
        self._checked = True  # until a refusal below
        if known is None and lost is None:
            return h_now  # nothing driven yet: the session starts where the robot is
        tolerance = getattr(self.controller, "tolerance", 1e-3)
        origin = getattr(self.controller, "origin", np.zeros(6))

        def at(h):
            return h is not None and bool(np.all(np.abs(h_now - h) <= tolerance))
        # What a reset or power-up reports: machine position 0 on every axis.
        reset_like = bool(np.all(np.abs(h_now + origin) <= tolerance))
        if (lost is None and at(known)) or (not reset_like and (at(known) or at(in_flight))):
            return h_now
        if getattr(self.controller, "homed", None) is True:
            self.journal.append({"record": "resume", "homed": True,
                                 "h": h_now.tolist(), "time": timestamp()})
            return h_now
        if confirm:
            self.journal.append({"record": "resume", "confirmed_position": h_now.tolist(),
                                 "time": timestamp()})
            return h_now
        self._checked = False
        now = ", ".join(f"{v:.3f}" for v in h_now)
        if lost is not None:
            why = (f"the robot's position is unknown since the fault at pose {lost['pose']} "
                   f"({lost['kind']}) and the controller reports h = {now}, neither where "
                   f"that move started nor its target: a controller reset or powered off "
                   f"reports h = 0 wherever the axes are")
        else:
            was = ", ".join(f"{v:.3f}" for v in known)
            why = (f"the controller reports h = {now} but the robot was last at h = {was}"
                   + ("" if in_flight is None else " (or going to the next pose)")
                   + ": it was reset or powered off and its position is lost")
        raise PositionLost(f"{why}; home it (robot home --cycle) or, having checked that the "
                           f"robot is at h = {now}, resume with --confirm-position")

    def reconnect(self, controller):
        """Go on with a (re)connected controller after a fault (its setup and position are
        checked before the next move)."""
        self.controller = controller
        self._position = None
        self._checked = False
        self.journal.append({"record": "resume", "time": timestamp()})
        self.state = "ready"

    # -- whole loop ------------------------------------------------------------------------
    def run(self, progress=None):
        """Drive, measure and record every pending pose; return how many were recorded.

        Raises :class:`SessionPaused` on a fault; returns early (state ``paused``)
        after :meth:`request_pause`.
        """
        if self.source is None:
            raise ValueError("run() needs a points source; without one, drive pose by pose "
                             "and pass the points to record()")
        count = 0
        total = len(self.journal.plan())
        while True:
            planned = self.next_pose()
            if planned is None:
                break
            if progress:
                progress(self.progress_fraction(), f"pose {planned.number} "
                         f"({total - len(self.pending()) + 1} of {total}): moving")
            h_read = self.drive(planned)
            if progress:
                progress(self.progress_fraction(), f"pose {planned.number}: measuring")
            points = self.measure(planned, h_read)
            self.record(planned, h_read, points)
            count += 1
            if self.take_pause_request():  # honoured: the next run() goes on
                return count
        if progress:
            progress(1.0, "all poses recorded")
        return count
