"""The faults of the motion layer: what a controller, its link or the CMM did wrong, by kind.

Every problem a controller reports, or fails to report, raises a
:class:`MotionFault`; its subclasses say which kind (``kind``: an error reply,
an alarm, a timeout, a lost connection, a garbled reply, a forbidding state).
:meth:`~.controller.Controller.move_and_wait` stops the robot before
re-raising one and records on it whether the stop was sent (``stop_sent``).
A CMM that cannot deliver points raises a :class:`CmmError`, an
:class:`~ThreePlanesWorkbench.core.errors.InputError` so that a session pauses
on it.
"""

from ThreePlanesWorkbench.core.errors import InputError


class MotionFault(Exception):
    """Something went wrong with the controller or its link; the move did not complete.

    ``stop_sent`` tells whether a stop (feed hold / halt) was sent afterwards.
    """

    kind = "fault"

    def __init__(self, message):
        super().__init__(message)
        self.message = message
        self.stop_sent = False

    def __str__(self):
        if self.stop_sent:
            return f"{self.message}; robot stopped (stop sent to the controller)"
        return self.message


class ControllerErrorReply(MotionFault):
    """The controller refused a command (grbl ``error:N``, GCS ``ERR?`` != 0)."""

    kind = "error"

    def __init__(self, code, text, command=None):
        where = f" to {command!r}" if command else ""
        super().__init__(f"controller replied error {code}{where}: {text}")
        self.code = code


class ControllerAlarm(MotionFault):
    """The controller raised an alarm (grbl ``ALARM:N``, GCS motion error)."""

    kind = "alarm"

    def __init__(self, code, text):
        super().__init__(f"controller alarm {code}: {text}")
        self.code = code


class ControllerTimeout(MotionFault):
    """No (complete) answer within the timeout."""

    kind = "timeout"


class ConnectionLost(MotionFault):
    """The serial link is gone (cable pulled, device closed, controller reset)."""

    kind = "connection"


class GarbledReply(MotionFault):
    """A reply that is not valid for the dialect (noise, wrong baud rate, other device)."""

    kind = "garbled"


class ControllerStateError(MotionFault):
    """The controller is in a state that forbids the request (alarm lock, hold, not at target)."""

    kind = "state"


class ControllerSetupError(ControllerStateError):
    """The controller's settings would make the session wrong; nothing was moved."""

    kind = "setup"


class CmmError(InputError):
    """The CMM could not deliver points: an error reply, an event error, no answer
    within the timeout, or a lost connection.

    ``kind`` is ``"refused"`` (an ``!`` answer), ``"event"`` (an ``E``-tag error),
    ``"timeout"``, ``"dropped"`` or ``"state"`` (not homed, unknown tool, no
    radius: the client refuses); ``error`` the server's
    :class:`~.ipp_response.IppError` when there is one.
    """

    def __init__(self, message, file=None, kind="refused", error=None):
        super().__init__(message, file=file)
        self.kind = kind
        self.error = error

    def with_context(self, context):
        """The same error with ``context`` (the pose and point) before its message."""
        return CmmError(f"{context}: {self.message}", file=self.file, kind=self.kind,
                        error=self.error)
