"""The serial link: garbled bytes, timeouts and ports that cannot be opened, named."""
import pytest
import serial

from ThreePlanesWorkbench.motion.faults import ConnectionLost, ControllerTimeout, GarbledReply
from ThreePlanesWorkbench.motion.serial_link import SerialLink, open_serial


def test_serial_link_reports_garbage_and_timeouts():
    port = serial.serial_for_url("loop://", timeout=0.01)
    link = SerialLink(port, name="loop://")
    port.write(b"\xff\xfe garbage\r\n")
    with pytest.raises(GarbledReply, match="garbled"):
        link.readline(0.2)
    with pytest.raises(ControllerTimeout, match="no reply within 0.05 s"):
        link.readline(0.05)
    link.close()


def test_open_serial_names_the_port_it_cannot_open():
    with pytest.raises(ConnectionLost, match="/nonexistent/ttyX: cannot open the port"):
        open_serial("/nonexistent/ttyX")
    with pytest.raises(ConnectionLost, match="unknown tpsim option"):
        open_serial("tpsim://?colour=red")
