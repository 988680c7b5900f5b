"""``robot session``: run a journaled measurement session, resume it, check it in a dry
run, export its SPEC CSVs.

Each pose is driven and measured by ``usecases.drive.DriveSession`` (the loop the Drive
the robot panel shares); the journal's format is ``motion/journal.py``'s, the plan's
checks ``motion/session_plan.py``'s. The options are ``cli/robot.py``'s.
"""

import os
import sys

from ThreePlanesWorkbench.cli.robot_link import (comma_numbers, connect, controller_kwargs,
                                                 dialect_of, fault_exit, log_file,
                                                 origin_option, traffic_log)
from ThreePlanesWorkbench.cli.stop_signals import StopOnSignals
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.plane_map import parse_plane_map
from ThreePlanesWorkbench.formats.output_paths import check_writable
from ThreePlanesWorkbench.motion import dialects
from ThreePlanesWorkbench.motion.controller import DryRunController
from ThreePlanesWorkbench.motion.faults import MotionFault
from ThreePlanesWorkbench.motion.journal import Journal
from ThreePlanesWorkbench.usecases.cmm_source import KINDS, SourceSpec, points_source
from ThreePlanesWorkbench.usecases.drive import (DriveSession, dry_run_session, journal_origin,
                                                 paused_since, resume_journal, start_journal)
from ThreePlanesWorkbench.usecases.outputs import check_outputs_spare_inputs
from ThreePlanesWorkbench.usecases.session_export import (check_export, export_files,
                                                          export_session)
from ThreePlanesWorkbench.usecases.session_plan_files import plan_session_files


def _confirm_clear(args):
    """How an I++ CMM's held error gets cleared: --clear-errors, else ask on a terminal."""
    if args.clear_errors:
        return lambda text: True
    if not sys.stdin.isatty():
        return None

    def ask(text):
        try:
            return input(f"{text} [y/N] ").strip().lower() in ("y", "yes")
        except EOFError:
            return False
    return ask


def _source(args, cmm_spec, diagnostics, plan_targets=(), since=None):
    """The points source of ``--cmm`` (``usecases.cmm_source.points_source``)."""
    if args.cmm is None:
        raise InputError(f"--cmm is required: {KINDS}")
    live = cmm_spec.kind == "ipp"
    source = points_source(cmm_spec, parse_plane_map(args.planes), timeout=args.cmm_timeout,
                           touch_points=args.touch_points, clearance=args.clearance,
                           tool=args.tool, home=args.home_cmm,
                           confirm_clear=_confirm_clear(args) if live else None,
                           log=(traffic_log(args, args.journal + ".log", "cmm ") if live
                                else None),
                           plan_targets=plan_targets, since=since, diagnostics=diagnostics)
    if live:
        print(source.describe(), file=sys.stderr)
    return source


def _progress(fraction, message):
    print(f"[{fraction:4.0%}] {message}", file=sys.stderr, flush=True)


def session(args, diagnostics):
    """Run ``robot session run|resume|export``; the exit status (cli/robot.py's docstring)."""
    if args.session_action == "export":
        check_outputs_spare_inputs(export_files(args.out), [args.journal])
        journal = Journal.open(args.journal, repair=False, diagnostics=diagnostics)
        for path in export_session(journal, args.out, diagnostics):
            print(path)
        return 0
    if args.session_action == "run":
        return _session_run(args, diagnostics)
    return _session_resume(args, diagnostics)


def _session_run(args, diagnostics):
    cmm_spec = SourceSpec.parse(args.cmm)
    if not args.dry_run:  # a dry run writes nothing
        check_outputs_spare_inputs(
            [args.journal, log_file(args, args.journal + ".log")] + export_files(args.export),
            [args.params, args.poses, args.touch_points] + list(cmm_spec.reads))
    args.dialect = dialect_of(args.port, args.dialect)
    _, limits, header = plan_session_files(args.params, args.poses, args.stroke, args.max_feed,
                                           args.feed, diagnostics=diagnostics, port=args.port,
                                           dialect=args.dialect)
    if args.dry_run:
        return _session_dry_run(args, header, paths_checked=True)
    # Every output before the session starts: an --export refused after hours of
    # measuring would be found too late.
    check_writable(args.journal)
    if os.path.exists(args.journal):
        raise InputError("the journal exists already: resume it (robot session resume) or "
                         "choose another file", file=args.journal)
    if args.export:
        check_export(args.export)
    source = _source(args, cmm_spec, diagnostics, [p["target"] for p in header["plan"]])

    return _drive_session(args, lambda controller: start_journal(args.journal, header,
                                                                 controller),
                          source, args.journal, limits.stroke, diagnostics)


def _session_dry_run(args, header, paths_checked=False):
    """Check the whole plan (strokes, reachability, paths) and print every line.

    ``paths_checked``: the moves of the plan, from home, were path-checked already
    (by ``plan_session``); a resumed plan's moves are checked here, all at once.
    """
    try:
        controller = DryRunController(dialects.dialect_class(args.dialect),
                                      **controller_kwargs(args))
    except ValueError as exc:
        raise InputError(str(exc)) from None
    dry_run_session(header, controller, args.feed, args.timeout, paths_checked,
                    on_move=lambda pose, target, h: print(
                        f"# pose {pose}: {comma_numbers(target)} -> h = {comma_numbers(h)} mm"),
                    on_reached=lambda pose: print(f"# (take the probe points of pose {pose})"))
    print(f"dry run: {len(header['plan'])} poses checked; nothing sent, no journal written",
          file=sys.stderr)
    return 0


def _session_resume(args, diagnostics):
    cmm_spec = SourceSpec.parse(args.cmm)
    if not args.dry_run:
        # The journal is read and appended to by design; nothing else may touch it.
        check_outputs_spare_inputs(
            [log_file(args, args.journal + ".log")] + export_files(args.export),
            [args.journal, args.touch_points] + list(cmm_spec.reads))
    journal = Journal.open(args.journal, diagnostics=diagnostics)
    # the controller the session started with, unless told otherwise
    options = journal.header.get("options", {})
    args.port = args.port or options.get("port")
    args.dialect = dialect_of(args.port, args.dialect or options.get("dialect"))
    # The moves of a session are made from one origin: the journal's.
    origin = journal_origin(journal, origin_option(args), what=f"--origin {args.origin}",
                            remedy="resume with the journal's (leave --origin out)")
    if origin is not None and not isinstance(origin, str):
        args.origin = origin.tolist()
    if args.dry_run:
        done = journal.recorded()
        left = [p for p in journal.header["plan"] if p["pose"] not in done]
        header = dict(journal.header, plan=left)
        print(f"# {len(done)} poses recorded, {len(left)} to go", file=sys.stderr)
        return _session_dry_run(args, header)
    if args.export:
        check_export(args.export)
    # A file written while the session was paused is new to it (usecases.drive.paused_since).
    source = _source(args, cmm_spec, diagnostics, [p.target for p in journal.plan()],
                     since=paused_since(journal))
    return _drive_session(args, lambda controller: resume_journal(journal, controller),
                          source, args.journal, journal.limits().stroke, diagnostics)


def _drive_session(args, make_journal, source, journal_path, stroke, diagnostics):
    """Connect (setup checked for ``stroke``), then create/reopen the journal
    (``make_journal(controller)``: a failed connection leaves none), check that a
    resumed session's position is trusted, and run it (``usecases.drive.DriveSession``;
    an ending signal calls its stop)."""
    log = traffic_log(args, journal_path + ".log")
    controller = None
    try:
        try:
            controller = connect(args, log, diagnostics, stroke=stroke)
            journal = make_journal(controller)
        except MotionFault as fault:
            return fault_exit(args, fault)
        with DriveSession(journal, controller, source, feed=args.feed, timeout=args.timeout,
                          diagnostics=diagnostics) as session, \
                StopOnSignals.calling(session.stop):
            if args.session_action == "resume":
                try:
                    session.check_position(confirm=args.confirm_position)
                except MotionFault as fault:
                    return fault_exit(args, fault)
            result = session.run(on_progress=_progress)
        if result.paused is not None:
            print(f"error: {journal.path}: {result.paused}; {result.done} of {result.total} "
                  f"poses recorded; fix the cause, then: robot session resume --journal "
                  f"{journal.path} ...", file=sys.stderr)
            return 1
    finally:
        if controller is not None:
            controller.close()
        if hasattr(source, "close"):
            source.close()
        log.close()
    print(f"recorded {result.recorded} poses ({result.done} of {result.total}); "
          f"journal {journal.path}")
    if args.export:
        for path in export_session(journal, args.export, diagnostics):
            print(path)
    return 0
