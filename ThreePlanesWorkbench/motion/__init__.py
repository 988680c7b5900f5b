"""Motion: controller drivers, a controller simulator, measurement sessions (pyserial, no FreeCAD).

Importing this package registers the ``tpsim://`` pyserial URL scheme (the
controller simulator) through ``serial.protocol_handler_packages``.
"""

import serial as _serial

_HANDLERS = "ThreePlanesWorkbench.motion.urlhandler"
if _HANDLERS not in _serial.protocol_handler_packages:
    _serial.protocol_handler_packages.append(_HANDLERS)
