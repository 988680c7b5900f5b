"""grblHAL's own firmware, built as its PC simulator, on a pseudo-terminal (a test peer).

The simulator (``scripts/build-grblhal-sim.sh`` builds it once into
``build/grblhal-sim/``) speaks the serial protocol on its stdin/stdout, which
must be a terminal (through pipes its replies stay buffered). :class:`GrblHalFirmware`
runs it on the slave side of one pseudo-terminal and offers the slave of a
second one to the product; a thread copies bytes between the two masters, as
``socat PTY,raw,echo=0 EXEC:...,pty,raw,echo=0`` would. The settings live in
an EEPROM file of the instance's folder, so they survive :meth:`kill` +
:meth:`start` (a power cut and a restart of the controller).

Run as a script it prints the device path and serves until Ctrl-C:
``/usr/bin/python3 tests/engine/grblhal_firmware.py [DIR]``.
"""

import os
import pty
import select
import subprocess
import sys
import termios
import threading
import time
import tty

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD_SCRIPT = os.path.join(ROOT, "scripts", "build-grblhal-sim.sh")


def build_simulator():
    """Path of the built simulator (building it first when needed), or None with the
    reason when it cannot be built here (no compiler, no sources)."""
    result = subprocess.run([BUILD_SCRIPT], capture_output=True, text=True)
    if result.returncode != 0:
        return None, result.stderr.strip()
    return result.stdout.strip().splitlines()[-1], ""


def _raw(fd):
    tty.setraw(fd)
    attrs = termios.tcgetattr(fd)
    attrs[3] &= ~termios.ECHO
    termios.tcsetattr(fd, termios.TCSANOW, attrs)


class GrblHalFirmware:
    """One grblHAL simulator, its EEPROM in ``folder``, reachable at :attr:`path`.

    :attr:`path` (the product's side) stays the same across :meth:`kill` and
    :meth:`start`: a controller restarted behind the same serial port.
    """

    def __init__(self, binary, folder):
        self.binary = binary
        self.folder = folder
        os.makedirs(folder, exist_ok=True)
        self._user_master, user_slave = pty.openpty()
        _raw(user_slave)
        self.path = os.ttyname(user_slave)
        # The slave stays open here as well: the product closing its port must not
        # hang up the master (EIO) between two connections.
        self._user_slave = user_slave
        self.process = None
        self._sim_master = None
        self._stop = threading.Event()
        self._thread = None

    def start(self):
        """Start (or restart) the firmware; its banner comes on the port."""
        assert self.process is None
        self._sim_master, sim_slave = pty.openpty()
        _raw(sim_slave)
        self.process = subprocess.Popen(
            [self.binary, "-n", "-s", "step.out", "-b", "block.out", "-e", "EEPROM.DAT"],
            stdin=sim_slave, stdout=sim_slave, stderr=subprocess.DEVNULL, cwd=self.folder,
            close_fds=True)
        os.close(sim_slave)
        self._stop.clear()
        self._thread = threading.Thread(target=self._copy, args=(self._sim_master,),
                                        daemon=True)
        self._thread.start()
        return self

    def _copy(self, sim):
        user = self._user_master
        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([sim, user], [], [], 0.05)
                for src, dst in ((sim, user), (user, sim)):
                    if src in ready:
                        data = os.read(src, 4096)
                        if data:
                            os.write(dst, data)
            except OSError:
                return  # the firmware's side closed (killed)

    def kill(self):
        """Power cut: SIGKILL, nothing saved beyond what the firmware already wrote."""
        if self.process is None:
            return
        self.process.kill()
        self.process.wait()
        self._halt_copy()

    def stop(self):
        """Shut the firmware down cleanly (Ctrl-F on its input: the EEPROM file with the
        settings is written and closed), else kill it after 5 s."""
        if self.process is None:
            return
        try:
            os.write(self._sim_master, b"\x06")
            self.process.wait(5)
        except (OSError, subprocess.TimeoutExpired):
            self.process.kill()
            self.process.wait()
        self._halt_copy()

    def _halt_copy(self):
        self._stop.set()
        self._thread.join()
        os.close(self._sim_master)
        self._sim_master = None
        self.process = None

    def close(self):
        self.stop()
        for fd in (self._user_master, self._user_slave):
            os.close(fd)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


if __name__ == "__main__":
    binary, why = build_simulator()
    if binary is None:
        sys.exit(why)
    folder = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build", "grblhal-run")
    with GrblHalFirmware(binary, folder).start() as fw:
        print(fw.path, flush=True)
        try:
            while fw.process.poll() is None:
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass
