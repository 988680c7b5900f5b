"""pyserial URL handlers of the project (``serial.protocol_handler_packages`` entry).

``tpsim://`` is the controller simulator (:mod:`.protocol_tpsim`).
"""
