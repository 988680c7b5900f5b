"""``robot``: drive the robot's controller (SPEC.md section 3).

    robot ports
    robot move    --port URL --params R.json --pose x,y,z,phi,theta,psi [--dialect grbl|gcs]
    robot home    --port URL [--cycle] [--origin X,Y,Z,A,B,C|here]
    robot session run    --port URL --params R.json --poses poses.csv --journal J --cmm SOURCE
                         [--origin X,Y,Z,A,B,C|here]
    robot session resume --port URL --journal J --cmm SOURCE [--clear-alarm]
                         [--confirm-position]
    robot session export --journal J --out DIR
    robot simulator [--dialect grbl|gcs] [--faults SPEC] [--time-factor F]

``--cmm ipp://HOST[:PORT]`` drives a live CMM over I++ DME (``--touch-points``
home.csv, ``--tool NAME``, ``--clearance MM``, ``--home-cmm``, ``--clear-errors``;
see motion/ipp_source.py and motion/probe_path.py).

``--port`` takes a device path or any pyserial URL (``socket://``,
``rfc2217://``, ``loop://``, and ``tpsim://`` for the project's controller
simulator). Link i is driven by the i-th axis letter (``--axes``, default
XYZABC for grbl, 1..6 for GCS) unless ``--link-axes`` maps them otherwise.
Every command sent and every reply is logged with a UTC timestamp
(``--log``; sessions log beside their journal).

grbl controllers are identified and their settings checked at connection
(motion/grbl.py); ``--origin`` is the machine position of h = 0 where the
controller homes; ``resume`` refuses a position a reset or power loss may have
lost unless ``--confirm-position`` (motion/session.py ``check_position``).

Exit status: 0 done; 2 refused before anything was sent (bad input: a pose
out of reach or outside the strokes, a bad file); 1 the controller or the
link failed (the robot was stopped, feed hold sent when the link was alive)
or the session paused; 128 + the signal's number when a signal ended it: 130 Ctrl-C
(SIGINT), 143 SIGTERM (``timeout``, service managers), 129 SIGHUP (a closed terminal
or SSH link); the robot is stopped first and a session journals it. A signal the
process was started with ignored (``nohup``) stays ignored.

This module holds the command's options and its actions but sessions: ``robot
session`` is cli/robot_session.py, the link to the controller (options, traffic
log, a fault's message) cli/robot_link.py, the ending signals cli/stop_signals.py.
"""

import signal
import sys
import threading

import numpy as np

from ThreePlanesWorkbench.cli.robot_link import (comma_numbers, connect, fault_exit, log_file,
                                                 traffic_log)
from ThreePlanesWorkbench.cli.robot_session import session
from ThreePlanesWorkbench.cli.stop_signals import StopOnSignals
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.motion import dialects
from ThreePlanesWorkbench.motion.faults import MotionFault
from ThreePlanesWorkbench.motion.safety import (MotionLimits, displacements_for_poses,
                                                parse_stroke)
from ThreePlanesWorkbench.motion.serial_link import list_ports
from ThreePlanesWorkbench.motion.simulator import ControllerSimulator, PtyServer
from ThreePlanesWorkbench.usecases.drive import home_cycle, move_to
from ThreePlanesWorkbench.usecases.outputs import check_outputs_spare_inputs
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters

#: The traffic log of move and home (sessions log beside their journal).
DRIVE_LOG = "threeplanes-robot.log"


def _motion_options(p, params=True):
    p.add_argument("--port", help="device path or pyserial URL (e.g. /dev/ttyUSB0, "
                                  "socket://host:port, tpsim://name?dialect=grbl); "
                                  "resume: the journal's by default")
    p.add_argument("--dialect", choices=dialects.DIALECTS,
                   help="controller language (default grbl; resume: the journal's)")
    p.add_argument("--baudrate", type=int, default=115200)
    p.add_argument("--axes", help="the controller's axis names in the order it reports "
                                  "positions: XYZABC (grbl default), XYZUVW, or 1,2,3,4,5,6 "
                                  "(GCS default)")
    p.add_argument("--link-axes", help="axis of link 1..6, e.g. ZYXCBA (default: the axes "
                                       "in order)")
    p.add_argument("--feed", type=float, help="feed, mm/min (default: the maximum feed)")
    p.add_argument("--max-feed", type=float, default=600.0,
                   help="feed cap, mm/min (default 600)")
    if params:
        p.add_argument("--stroke", help="stroke of every track LO:HI, mm, when the parameters "
                                        "give none")
    p.add_argument("--timeout", type=float, help="seconds a move may take (default: twice its "
                                                 "time at the feed + 5 s)")
    p.add_argument("--reply-timeout", type=float, default=2.0,
                   help="seconds to wait for any reply (default 2)")
    p.add_argument("--poll", type=float, default=0.05, help="status poll interval, s")
    p.add_argument("--clear-alarm", action="store_true",
                   help="unlock a controller in alarm first ($X / ERR?) - check the robot!")
    p.add_argument("--origin", help="grbl: the machine position (mm) of h = 0 of each link, "
                                    "X,Y,Z,A,B,C, or 'here' (the robot stands at its home "
                                    "pose); needed where the controller homes (default 0; "
                                    "resume: the journal's)")
    p.add_argument("--log", help="traffic log file, appended ('-' for stderr)")
    p.add_argument("--dry-run", action="store_true",
                   help="send nothing; print what would be sent")


def add_arguments(parser):
    sub = parser.add_subparsers(dest="action", metavar="ACTION")
    sub.required = True
    sub.add_parser("ports", help="list the serial ports")

    p = sub.add_parser("move", help="move the platform to a pose (inverse kinematics, limits "
                                    "checked, wait until idle)")
    _motion_options(p)
    p.add_argument("--params", required=True, help="robot parameters JSON (nominal or "
                                                   "calibrated)")
    p.add_argument("--pose", required=True, help="x,y,z,phi,theta,psi (mm, degrees) of bTp")

    p = sub.add_parser("home", help="move every motor to h = 0 (the home pose)")
    _motion_options(p)
    p.add_argument("--params", help="robot parameters JSON (for the path check)")
    p.add_argument("--cycle", action="store_true",
                   help="run the controller's own homing/referencing cycle ($H / FRF) instead")

    p = sub.add_parser("session", help="journaled measurement session")
    ssub = p.add_subparsers(dest="session_action", metavar="STEP")
    ssub.required = True
    for name, text in (("run", "start a session from a plan of poses"),
                       ("resume", "go on with a session from its journal")):
        q = ssub.add_parser(name, help=text)
        _motion_options(q, params=(name == "run"))
        q.add_argument("--journal", required=True, help="session journal (JSON lines)")
        if name == "run":
            q.add_argument("--params", required=True, help="robot parameters JSON whose "
                                                           "inverse kinematics drives the poses")
            q.add_argument("--poses", required=True, help="planned poses CSV "
                                                          "(pose,x,y,z,phi,theta,psi)")
        q.add_argument("--cmm", help="probe points: watch:DIR (new file per pose), "
                                     "file:POINTS (imported, all poses), prompt (ask), "
                                     "ipp://HOST[:PORT] (live CMM, I++ DME; needs "
                                     "--touch-points), twin:SEED (the digital twin)")
        q.add_argument("--touch-points", help="ipp: a home measurement (points with i,j,k) "
                                              "giving where to touch each plane")
        q.add_argument("--clearance", type=float, metavar="MM",
                       help="ipp: the probe's clearance above the planes while it moves "
                            "between points, planes and poses (default 10 mm)")
        q.add_argument("--tool", metavar="NAME", help="ipp: ChangeTool to this tool first "
                                                      "(default: the active tool)")
        q.add_argument("--home-cmm", action="store_true",
                       help="ipp: Home() the CMM when it is not homed (else refused)")
        q.add_argument("--clear-errors", action="store_true",
                       help="ipp: ClearAllErrors() without asking when the CMM holds an "
                            "error - check the machine first!")
        q.add_argument("--planes", help="alpha=LABEL,beta=LABEL,gamma=LABEL (CMM labels)")
        q.add_argument("--cmm-timeout", type=float,
                       help="seconds to wait for a pose's points file (watch:, default 3600) "
                            "or for each CMM answer (ipp:, default 60)")
        q.add_argument("--export", metavar="DIR", help="when done, write points.csv, "
                                                       "motors.csv, poses.csv into DIR")
        if name == "resume":
            q.add_argument("--confirm-position", action="store_true",
                           help="the robot is where the controller reports it (checked by "
                                "you): resume although a reset or power loss may have lost "
                                "its position")
    q = ssub.add_parser("export", help="write the journal's SPEC CSVs")
    q.add_argument("--journal", required=True)
    q.add_argument("--out", required=True, metavar="DIR",
                   help="folder for points.csv, motors.csv, poses.csv")

    p = sub.add_parser("simulator", help="serve the controller simulator on a pseudo-terminal "
                                         "(prints its device path)")
    p.add_argument("--dialect", choices=dialects.DIALECTS, default="grbl")
    p.add_argument("--faults", default="", help="KIND@N,... (error, alarm, drop, silence, "
                                                "garble; N = move number)")
    p.add_argument("--time-factor", type=float, default=1.0,
                   help="simulated motion time scale (0.01 = 100x faster)")
    p.add_argument("--limits", default="-40:40", help="soft limits LO:HI, mm")
    p.add_argument("--axes", help="axis letters (grbl, default XYZABC)")


def _parse_pose(text):
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 6 or not np.all(np.isfinite(values)):
        raise InputError(f"--pose {text!r} is not six numbers x,y,z,phi,theta,psi "
                         f"(mm, degrees)")
    return np.array(values)


# -- actions ---------------------------------------------------------------------------------
def _ports(args):
    ports = list_ports()
    for device, description, hwid in ports:
        print(f"{device}\t{description}\t{hwid}")
    if not ports:
        print("no serial ports found (pyserial URLs such as socket://host:port or "
              "tpsim:// work too)", file=sys.stderr)
    return 0


def _move(args, diagnostics):
    params = read_parameters(args.params, diagnostics=diagnostics)
    limits = MotionLimits.for_params(params, args.stroke, args.max_feed, source=args.params)
    feed = limits.feed(args.feed)
    pose = _parse_pose(args.pose)
    # refused before connecting when unreachable or outside the stroke (from home)
    displacements_for_poses(params, pose[None], limits, labels=["the pose"])

    def move(controller, log):
        start = controller.position()
        if args.dry_run:
            print("(dry run: the path is checked from home, h = 0)", file=sys.stderr)
        # A drive model's commands depend on where the robot stands: from its position,
        # the directions of its motors' last motions unknown.
        h = displacements_for_poses(params, pose[None], limits, labels=["the pose"],
                                    start=start, up=np.full(6, np.nan))[0]
        log.note(f"move to pose {comma_numbers(pose)}: h = {comma_numbers(h)} mm")
        return move_to(controller, h, feed, args.timeout, start=start, params=params)

    return _drive(args, move, diagnostics, stroke=limits.stroke)


def _home(args, diagnostics):
    params = read_parameters(args.params, diagnostics=diagnostics) if args.params else None
    limits = MotionLimits(np.tile([-np.inf, np.inf], (6, 1)), args.max_feed)
    feed = limits.feed(args.feed)

    def home(controller, log):
        if args.cycle:
            def progress(state, h):
                print(f"homing: {state}, h = {comma_numbers(h)} mm", file=sys.stderr, flush=True)
            return home_cycle(controller, args.timeout,
                              progress=None if args.dry_run else progress)
        return move_to(controller, np.zeros(6), feed, args.timeout, params=params,
                       what="the move home")

    return _drive(args, home, diagnostics, homing=args.cycle)


def _drive(args, action, diagnostics, stroke=None, homing=False):
    """Connect, run ``action(controller, log)`` -> displacements read back, print them.

    A controller or link fault stops the robot and exits as :func:`fault_exit`
    says; the port and the traffic log are closed whatever happens.
    """
    # The log is appended to: appended to the parameters, it would spoil them.
    check_outputs_spare_inputs([log_file(args, DRIVE_LOG)], [args.params])
    log = traffic_log(args, DRIVE_LOG)
    controller = None
    try:
        controller = connect(args, log, diagnostics, stroke=stroke, homing=homing)
        h_read = action(controller, log)
    except MotionFault as fault:
        return fault_exit(args, fault)
    except KeyboardInterrupt as interrupt:
        # move_and_wait stops its own move; a homing cycle (or anything else) not yet
        if controller is not None and not hasattr(interrupt, "stop_sent"):
            interrupt.stop_sent = controller.safe_stop(str(interrupt) or "interrupted")
        raise
    finally:
        if controller is not None:
            controller.close()
        log.close()
    print(f"h = {comma_numbers(h_read)} mm")
    return 0


def _simulator(args):
    try:
        sim = ControllerSimulator(args.dialect, faults=args.faults, time_factor=args.time_factor,
                                  limits=parse_stroke(args.limits, "--limits"), axes=args.axes)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    done = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: done.set())
    with PtyServer(sim) as server:
        print(server.path, flush=True)
        print(f"simulated {args.dialect} controller on {server.path}; Ctrl-C to stop",
              file=sys.stderr, flush=True)
        while not done.wait(0.2):
            if sim.dropped:
                print("the simulated connection dropped", file=sys.stderr)
                break
    return 0


def _say(text):
    """One line on stderr, which a closed terminal may no longer take (EIO)."""
    try:
        print(text, file=sys.stderr, flush=True)
    except OSError:
        pass


def run(args, diagnostics):
    actions = {"ports": lambda: _ports(args), "move": lambda: _move(args, diagnostics),
               "home": lambda: _home(args, diagnostics),
               "session": lambda: session(args, diagnostics)}
    if args.action not in actions:
        return _simulator(args)  # a server: TERM and INT end it cleanly, status 0
    try:
        with StopOnSignals():
            return actions[args.action]()
    except KeyboardInterrupt as interrupt:
        signum = getattr(interrupt, "signum", signal.SIGINT)
        name = getattr(interrupt, "name", "Ctrl-C")
        stopped = getattr(interrupt, "stop_sent", None)
        told = {True: "a stop was sent to the controller",
                False: "no stop could be sent (the link was down or nothing was moving)",
                None: "nothing was moving"}[stopped]
        _say(f"error: interrupted by {name}; {told}")
        return 128 + int(signum)


__all__ = ["add_arguments", "run"]
