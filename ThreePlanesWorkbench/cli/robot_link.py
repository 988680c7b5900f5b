"""The robot command's link to its controller: the options read into a connected (or
dry-run) controller, the traffic log, and a fault's one-line message.

Shared by ``robot move``/``home`` (cli/robot.py) and ``robot session``
(cli/robot_session.py); what connecting checks is
``usecases.connection.connect_controller``'s.
"""

import sys

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.output_paths import check_writable
from ThreePlanesWorkbench.motion import dialects
from ThreePlanesWorkbench.motion.controller import DryRunController
from ThreePlanesWorkbench.motion.serial_link import TrafficLog
from ThreePlanesWorkbench.usecases.connection import (ControllerOptions, connect_controller,
                                                      parse_origin)


def axis_names(text):
    """``--axes``/``--link-axes``: "XYZABC" or "1,2,3,4,5,6" as a list of axis names (None:
    not given)."""
    if text is None:
        return None
    return [a.strip() for a in text.split(",")] if "," in text else list(text.strip())


def controller_kwargs(args):
    """The keyword arguments of a controller (a dry-run one too) from the command's options."""
    kwargs = {"axis_names": axis_names(args.axes), "link_axes": axis_names(args.link_axes),
              "reply_timeout": args.reply_timeout, "poll_interval": args.poll}
    origin = origin_option(args)
    if origin is not None and not isinstance(origin, str):
        kwargs["origin"] = origin
    return kwargs


def origin_option(args):
    """``--origin``: None, ``"here"`` or the (6,) machine positions of h = 0 (mm)."""
    text = getattr(args, "origin", None)
    if text is None:
        return None
    if getattr(args, "dialect", None) == "gcs":
        raise InputError("--origin is for grbl controllers (a PI controller references its "
                         "axes itself)")
    return parse_origin(text, "--origin")


def log_file(args, default):
    """The traffic log file the command appends to, or None (dry run, or stderr)."""
    if args.dry_run:
        return None  # nothing is sent, nothing to log
    target = args.log or default
    return None if target == "-" else target


def traffic_log(args, default, label=""):
    """The ``TrafficLog`` of ``--log`` (else ``default``; ``-``: stderr; a dry run: none)."""
    if args.dry_run:
        return TrafficLog(None)
    target = log_file(args, default)
    if target is not None:
        check_writable(target)
    return TrafficLog(sys.stderr if target is None else target, label=label)


def _controller_options(args):
    """The ``usecases.connection.ControllerOptions`` of the command's options."""
    return ControllerOptions(port=args.port, dialect=args.dialect, baudrate=args.baudrate,
                             axis_names=axis_names(args.axes),
                             link_axes=axis_names(args.link_axes),
                             reply_timeout=args.reply_timeout, poll_interval=args.poll,
                             origin=origin_option(args), clear_alarm=args.clear_alarm)


def connect(args, log, diagnostics, stroke=None, homing=False):
    """A connected controller (``usecases.connection.connect_controller``), or a dry-run one;
    InputError for bad options.

    The controller's setup is checked for moves within ``stroke`` (6, 2) mm, or for
    its homing cycle (``homing``: a controller in alarm is accepted). Its warnings
    go to ``diagnostics`` (stderr, one ``warning:`` line each).
    """
    args.dialect = dialect_of(args.port, args.dialect)
    if args.dry_run:
        try:
            return DryRunController(dialects.dialect_class(args.dialect),
                                    **controller_kwargs(args))
        except ValueError as exc:
            raise InputError(str(exc)) from None
    if not args.port:
        raise InputError("--port is required (a device path or a pyserial URL)")
    return connect_controller(_controller_options(args), log, stroke=stroke, homing=homing,
                              diagnostics=diagnostics)


def dialect_of(port, given):
    """``given``, else a ``tpsim://`` URL's own, else grbl (``dialects.choose_dialect``)."""
    try:
        return dialects.choose_dialect(port, given)
    except ValueError as exc:
        raise InputError(str(exc)) from None


def fault_exit(args, fault):
    """Print a controller or link fault as one ``error:`` line naming the port; status 1."""
    message = str(fault)
    if args.port and not message.startswith(args.port):
        message = f"{args.port}: {message}"
    print(f"error: {message}", file=sys.stderr)
    return 1


def comma_numbers(h):
    """``h`` (mm, or a pose) as comma-separated numbers with four decimals."""
    return ",".join(f"{round(float(v), 4) + 0.0:.4f}" for v in h)  # + 0.0: no "-0.0000"
