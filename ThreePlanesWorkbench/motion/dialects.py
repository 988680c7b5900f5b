"""The controller dialects and the factory that opens a controller in one of them.

Above :mod:`.controller` (the dialect-neutral interface) and the dialects it
names (:mod:`.grbl`, :mod:`.gcs`), so that none of them imports another's
subclasses. A new dialect is a :class:`~.controller.Controller` subclass in a
module of its own, named here in :data:`CONTROLLERS`.
"""

from urllib.parse import parse_qs, urlsplit

from ThreePlanesWorkbench.motion.faults import ControllerTimeout, GarbledReply
from ThreePlanesWorkbench.motion.serial_link import SerialLink, open_serial
from ThreePlanesWorkbench.motion.gcs import GcsController
from ThreePlanesWorkbench.motion.grbl import GrblController

#: Dialect name -> controller class; grbl (the first) is the default.
CONTROLLERS = {"grbl": GrblController, "gcs": GcsController}
DIALECTS = tuple(CONTROLLERS)


def dialect_class(name):
    """The :class:`~.controller.Controller` subclass of dialect ``name`` of :data:`DIALECTS`."""
    if name not in CONTROLLERS:
        raise ValueError(f"unknown dialect {name!r} ({' or '.join(DIALECTS)})")
    return CONTROLLERS[name]


def choose_dialect(port, dialect=None):
    """The dialect to speak on ``port``: ``dialect`` if given, else the one a
    ``tpsim://...?dialect=`` URL names, else grbl.

    Raises ``ValueError`` when ``dialect`` contradicts the URL's: the simulated
    controller would answer every line in the other dialect.
    """
    named = None
    if isinstance(port, str) and port.startswith("tpsim://"):
        named = parse_qs(urlsplit(port).query).get("dialect", [None])[-1]
    if dialect and named and dialect != named:
        raise ValueError(f"the dialect is {dialect} but the simulated controller of {port} "
                         f"speaks {named}: give one of the two")
    return dialect or named or "grbl"


def open_controller(port, dialect=None, log=None, baudrate=115200, allow_alarm=False,
                    **kwargs):
    """Open ``port`` (device path or pyserial URL) and return a connected controller.

    ``dialect`` as :func:`choose_dialect` decides. A controller that does not
    answer the first exchange of that dialect is reported with the other
    dialect named (a PI controller addressed in grbl times out on ``?``). One in
    alarm is refused unless ``allow_alarm`` (to home or unlock it).
    """
    link = SerialLink(open_serial(port, baudrate=baudrate), log=log, name=port)
    controller = dialect_class(choose_dialect(port, dialect))(link, **kwargs)
    try:
        connect(controller, allow_alarm=allow_alarm)
    except BaseException:
        link.close()
        raise
    return controller


def connect(controller, allow_alarm=False):
    """``controller.connect(allow_alarm)``; a timeout or garbled answer of that first
    exchange names the other dialect (a PI controller addressed in grbl times out on ``?``)."""
    try:
        controller.connect(allow_alarm=allow_alarm)
    except (ControllerTimeout, GarbledReply) as exc:
        other = [d for d in DIALECTS if d != controller.dialect][0]
        exc.message = (f"{exc.message} (is it a {other} controller? the dialect spoken was "
                       f"{controller.dialect})")
        raise
