"""Motion: controller drivers, a controller simulator, measurement sessions (pyserial, no FreeCAD).

- :mod:`.controller`: the controller interface (:class:`~.controller.Controller`,
  dry runs and move deadlines); :mod:`.dialects`: the dialects and the factory
  that opens a controller in one; :mod:`.faults`: what can go wrong, by kind;
  :mod:`.serial_link`: the serial link with deadlines and the timestamped
  traffic log;
- :mod:`.grbl`, :mod:`.gcs`: grbl-1.1-style G-code and PI GCS; :mod:`.grbl_replies`:
  what a grbl-family controller's replies say (banners, firmware, status, codes);
- :mod:`.simulator`: a controller simulator on a pseudo-terminal or at
  ``tpsim://`` URLs (:mod:`.urlhandler`: the URL scheme), with injected faults;
- :mod:`.safety`: stroke, reachability and path checks before anything is sent;
- :mod:`.session`: the measurement session (step API for the GUI), driving the
  poses of :mod:`.session_plan` (each IK'd and checked) and recording them in
  :mod:`.journal` (the append-only, fsync'ed JSON-lines journal);
- :mod:`.cmm`: where probe points come from (watched folder, imported or typed
  points, the digital twin); :mod:`.ipp_source`: a live CMM over I++ DME as a
  source, through :mod:`.ipp` (the client), :mod:`.ipp_response` (its response
  parser) and :mod:`.probe_touch` (a touch compensated to the surface point);
  :mod:`.probe_path`: the CMM probe's clearance path around the corner;
  :mod:`.ipp_simulator`: a CMM that speaks I++ DME as its specification says.

Importing this package registers the ``tpsim://`` pyserial URL scheme (the
controller simulator) through ``serial.protocol_handler_packages``.
"""

import serial as _serial

_HANDLERS = "ThreePlanesWorkbench.motion.urlhandler"
if _HANDLERS not in _serial.protocol_handler_packages:
    _serial.protocol_handler_packages.append(_HANDLERS)
