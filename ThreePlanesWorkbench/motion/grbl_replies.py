"""What a grbl-family controller's replies say: banners, firmware, status reports, codes.

grblHAL, grbl and FluidNC (shared/docs/cmm-and-motion-notes.md): the banner a
controller prints when it (re)starts (:func:`is_banner`), the :class:`Firmware`
its ``$I`` lines name (:func:`identify`), the fields of a ``<...>`` status report
(:func:`parse_status`), and what ``error:N`` and ``ALARM:N`` mean on each family
(:func:`error_text`, :func:`alarm_text`; :func:`alarm_fault` makes the
:class:`~.faults.ControllerAlarm` of an alarm line). The controller that sends
the lines and reacts to these replies is :mod:`.grbl`.
"""

import re
from dataclasses import dataclass

import numpy as np

from ThreePlanesWorkbench.motion.faults import ControllerAlarm

#: A reset banner: ``Grbl 1.1h ['$' for help]``, ``GrblHAL 1.1f ['$' or '$HELP' for help]``,
#: FluidNC's ``Grbl 3.7 [FluidNC v3.7.8 ... '$' for help]``.
BANNER = re.compile(r"^Grbl(HAL)?\s+\S+\s*\[", re.IGNORECASE)


def is_banner(line):
    """True for the line a grbl-family controller prints when it (re)starts."""
    return bool(BANNER.match(line))


@dataclass
class Firmware:
    """What the controller says it is: ``family`` grblHAL, FluidNC, grbl or grbl-compatible,
    its version text, and the axis letters it reports (``$I``'s ``[AXS:6:XYZABC]``)."""

    family: str
    version: str = ""
    axes: str = ""

    def __str__(self):
        return f"{self.family} {self.version}".strip()


def identify(info_lines):
    """:class:`Firmware` from the lines of ``$I`` (and a banner, when one was seen)."""
    family, version, axes = "grbl-compatible", "", ""
    for line in info_lines:
        body = line.strip()
        if body.startswith("[VER:"):
            version = body[5:-1].rstrip(":")
            if "fluidnc" in body.lower():
                family = "FluidNC"
            elif family == "grbl-compatible" and re.match(r"\d", version):
                family = "grbl"
        elif body.upper() == "[FIRMWARE:GRBLHAL]" or body.lower().startswith("grblhal "):
            family = "grblHAL"
        elif body.startswith("[AXS:"):
            parts = body[5:-1].split(":")
            axes = parts[1] if len(parts) > 1 else ""
        elif "fluidnc" in body.lower():
            family = "FluidNC"
    return Firmware(family, version, axes)


def parse_status(text):
    """``(state, positions list or None, fields dict)`` of a ``<...>`` status report."""
    body = text.strip()[1:-1]
    parts = body.split("|")
    state = parts[0].split(":")[0]
    fields = {}
    for part in parts[1:]:
        if ":" in part:
            key, value = part.split(":", 1)
            fields[key] = value
    raw = fields.get("MPos", fields.get("WPos"))
    positions = None
    if raw is not None:
        try:
            positions = [float(v) for v in raw.split(",")]
        except ValueError:
            positions = None
    return state, positions, fields


def position_decimals(raw):
    """Decimals of each coordinate of a position field ('1.0000,2.000' -> [4, 3])."""
    return np.array([len(v.split(".")[1]) if "." in v else 0 for v in raw.split(",")])


#: grbl 1.1 error codes (1-38) and grblHAL's further ones (same numbering).
ERROR_TEXT = {
    1: "G-code words consist of a letter and a value; letter was not found",
    2: "missing the expected G-code word value or numeric value format is not valid",
    3: "'$' system command was not recognized or supported",
    4: "negative value received for an expected positive value",
    5: "homing cycle failure: homing is not enabled in the settings ($22)",
    6: "step pulse time must be at least 2 microseconds",
    7: "a settings read failed; the affected settings were restored to their defaults",
    8: "'$' command only allowed when the controller is Idle",
    9: "G-code commands are locked out during alarm or jog state",
    10: "soft limits cannot be enabled without homing also enabled",
    11: "maximum line length exceeded; the line was not executed",
    12: "a '$' setting value makes the step rate exceed the maximum supported",
    13: "safety door detected as opened and door state initiated",
    14: "build info or startup line exceeded the line length limit; not stored",
    15: "jog target exceeds machine travel; the jog was ignored",
    16: "jog command has no '=' or contains prohibited G-code",
    17: "laser mode requires a PWM output",
    18: "reset asserted",
    19: "non-positive value",
    20: "unsupported or invalid G-code command found in the block",
    21: "more than one G-code command of the same modal group in the block",
    22: "feed rate has not yet been set or is undefined",
    23: "G-code command in the block requires an integer value",
    24: "more than one G-code command that requires axis words in the block",
    25: "repeated G-code word found in the block",
    26: "no axis words found in the block for a command that requires them",
    27: "line number value is invalid",
    28: "G-code command is missing a required value word",
    29: "G59.x work coordinate systems are not supported",
    30: "G53 only allowed with G0 and G1 motion modes",
    31: "axis words found in the block when no command or modal state uses them",
    32: "G2 and G3 arcs require at least one in-plane axis word",
    33: "the motion command has an invalid target",
    34: "arc radius value is invalid",
    35: "G2 and G3 arcs require at least one in-plane offset word",
    36: "unused value words found in the block",
    37: "G43.1 dynamic tool length offset is not assigned to the tool length axis",
    38: "tool number greater than the maximum supported value or undefined tool",
    39: "value out of range",
    40: "G-code command not allowed while a tool change is pending",
    41: "spindle not running when motion commanded in CSS or spindle sync mode",
    42: "plane must be ZX for threading",
    43: "maximum feed rate exceeded",
    44: "RPM out of range",
    45: "only homing is allowed while a limit switch is engaged",
    46: "home the machine to continue (homing required: $H)",
    47: "ATC: current tool is not set (M61)",
    48: "value word conflict",
    49: "power-on self test failed; a hard reset is required",
    50: "emergency stop active",
    51: "motor fault",
    52: "setting value is out of range",
    53: "setting is not available, possibly because the driver does not support it",
    54: "retract position is less than drill depth",
    55: "attempt to home two auto-squared axes at the same time",
    56: "coordinate system is locked",
    57: "unexpected file demarcation",
    58: "port is not available",
    77: "authentication required",
    78: "access denied",
    79: "not allowed while a critical event is active",
    84: "could not open the file",
    86: "port is not usable",
    87: "tool in spindle",
    88: "no tool in spindle",
    253: "user-defined error",
}
#: grbl 1.1 alarm codes (1-9) and grblHAL's further ones.
ALARM_TEXT = {
    1: "hard limit triggered; machine position is likely lost, re-homing is recommended",
    2: "soft limit: the G-code motion target exceeds machine travel",
    3: "reset while in motion; machine position is likely lost, re-homing is recommended",
    4: "probe fail: not in the expected initial state",
    5: "probe fail: did not contact the workpiece",
    6: "homing fail: reset during the homing cycle",
    7: "homing fail: safety door opened during homing",
    8: "homing fail: pull-off travel failed to clear the limit switch",
    9: "homing fail: could not find the limit switch within the search distance "
       "(check the switches' wiring and the max travel $130-$135)",
    10: "emergency stop asserted; clear it and reset",
    11: "homing required: run the homing cycle ($H) to continue",
    12: "limit switch engaged; clear it before continuing",
    13: "probe protection triggered; clear it before continuing",
    14: "spindle at speed timeout",
    15: "homing fail: could not find the second limit switch of an auto-squared axis",
    16: "power-on self test failed",
    17: "motor fault",
    18: "homing fail: bad configuration",
    19: "Modbus exception: timeout or message error",
    20: "I/O expander communication failed",
    21: "non-volatile storage (EEPROM) failure",
    22: "buffer overflow",
}
#: Alarms after which the machine position can no longer be trusted.
POSITION_LOST_ALARMS = (1, 3, 6, 7, 8, 9, 10, 15)
#: The codes grbl 1.1 defines; beyond them each firmware numbers its own (FluidNC's
#: ALARM:14 is "unhomed", grblHAL's a spindle timeout): named for grblHAL only.
GRBL_ERRORS, GRBL_ALARMS = 38, 9


def error_text(code, family):
    """What ``error:code`` means on a firmware of ``family``."""
    if family == "grblHAL" or (isinstance(code, int) and code <= GRBL_ERRORS):
        return ERROR_TEXT.get(code, "unknown error")
    return f"error {code} of {family} (see its documentation)"


def alarm_text(code, family):
    """What ``ALARM:code`` means on a firmware of ``family``."""
    if family == "grblHAL" or (isinstance(code, int) and code <= GRBL_ALARMS):
        return ALARM_TEXT.get(code, "unknown alarm")
    return f"alarm {code} of {family} (see its documentation)"


def alarm_fault(line, family, context=""):
    """The :class:`ControllerAlarm` of an ``ALARM:N`` line, named by :func:`alarm_text`;
    ``position_lost`` for the alarms after which the machine position is not trusted."""
    code = reply_code(line[6:])
    alarm = ControllerAlarm(code, alarm_text(code, family) + context)
    alarm.position_lost = code in POSITION_LOST_ALARMS if family == "grblHAL" or \
        (isinstance(code, int) and code <= GRBL_ALARMS) else True
    return alarm


def reply_code(text):
    """The code of ``error:N`` or ``ALARM:N`` after the colon: an int, else its text."""
    try:
        return int(text.strip())
    except ValueError:
        return text.strip()
