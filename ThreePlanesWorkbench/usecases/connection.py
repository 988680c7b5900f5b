"""Connect to the robot's controller: how to reach it, its origin as typed, the port opened
and the controller identified and checked.

What the command line (``robot move|home|session``) and the Drive the robot panel
connect through before :mod:`.drive` drives. Origins are the machine positions
(mm) of h = 0 of each link (grbl), or ``"here"``.
"""

from dataclasses import dataclass

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import collector
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.units import MAX_PLAUSIBLE_MM
from ThreePlanesWorkbench.motion import dialects
from ThreePlanesWorkbench.motion.serial_link import SerialLink, open_serial


@dataclass
class ControllerOptions:
    """How to reach and set up a controller.

    ``origin``: None, ``"here"`` (the robot stands at its home pose) or the (6,)
    machine positions (mm) of h = 0 of each link (grbl). ``remedies`` replace the
    grbl controller's advice in refusals (the panel names its fields, the command
    line its options). ``reply_timeout`` and ``poll_interval`` in seconds.
    """

    port: str
    dialect: str = None
    baudrate: int = 115200
    axis_names: list = None
    link_axes: list = None
    reply_timeout: float = 2.0
    poll_interval: float = 0.05
    origin: object = None
    clear_alarm: bool = False
    remedies: dict = None

    def controller_kwargs(self):
        """The keyword arguments of the dialect's controller class."""
        kwargs = {"reply_timeout": self.reply_timeout, "poll_interval": self.poll_interval}
        if self.axis_names is not None:
            kwargs["axis_names"] = self.axis_names
        if self.link_axes is not None:
            kwargs["link_axes"] = self.link_axes
        if self.origin is not None and not isinstance(self.origin, str):
            kwargs["origin"] = np.asarray(self.origin, dtype=float)
        return kwargs




def parse_origin(text, name="the origin"):
    """An origin as typed: None (none given), ``"here"`` or the (6,) machine positions
    (mm) of h = 0 of each link, from ``X,Y,Z,A,B,C`` (or a sequence of six numbers);
    InputError naming ``name`` (the option or the field) otherwise."""
    if text is None:
        return None
    if isinstance(text, str) and text.strip().lower() == "here":
        return "here"
    try:
        values = np.array([float(v) for v in
                           (str(text).split(",") if isinstance(text, str) else text)])
    except (TypeError, ValueError):
        values = np.array([])
    if values.shape != (6,) or not np.all(np.isfinite(values)):
        raise InputError(f"{name} {text!r} is not six numbers X,Y,Z,A,B,C (mm, the machine "
                         f"position of h = 0 of each link) nor 'here'")
    if np.any(np.abs(values) > MAX_PLAUSIBLE_MM):
        # 1e308 reached the controller as a 300-digit target, and the path check as inf.
        raise InputError(f"{name} {text!r}: a machine position beyond {MAX_PLAUSIBLE_MM:g} mm")
    return values


def connect_controller(options, log=None, stroke=None, homing=False, allow_alarm=False,
                       check_setup=True, diagnostics=None):
    """The connected controller of ``options``; the port is closed again on any error.

    A controller in alarm is refused unless ``allow_alarm``, ``homing`` (its homing
    cycle clears it) or ``options.clear_alarm`` (unlocked here). With ``check_setup``
    its setup is checked for moves within ``stroke`` (6, 2) mm, or for its homing
    cycle (``homing``). What its settings make odd goes to ``diagnostics``, one item
    each, named by the port. InputError for a bad dialect or option; MotionFault
    when the controller refuses or does not answer.
    """
    diagnostics = collector(diagnostics)
    try:
        dialect = dialects.choose_dialect(options.port, options.dialect)
        cls = dialects.dialect_class(dialect)
        link = SerialLink(open_serial(options.port, options.baudrate), log=log,
                          name=options.port)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    try:
        try:
            controller = cls(link, **options.controller_kwargs())
        except ValueError as exc:
            raise InputError(str(exc)) from None
        if options.remedies and hasattr(controller, "remedies"):
            controller.remedies.update(options.remedies)
        dialects.connect(controller, allow_alarm=allow_alarm or options.clear_alarm or homing)
        for warning in getattr(controller, "warnings", []):
            diagnostics.warn(warning, file=options.port)
        if options.clear_alarm and getattr(controller, "state", "Alarm") == "Alarm":
            controller.clear_alarm()
        if isinstance(options.origin, str):  # "here"
            controller.set_origin()
        if check_setup:
            controller.check_setup(stroke, moving=not homing)
    except BaseException:
        link.close()
        raise
    return controller
