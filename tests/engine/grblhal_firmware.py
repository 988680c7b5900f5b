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
import shutil
import subprocess
import sys
import termios
import threading
import time
import tty

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD_SCRIPT = os.path.join(ROOT, "scripts", "build-grblhal-sim.sh")


class FirmwareBuildError(RuntimeError):
    """The firmware's build failed although cmake and a C compiler are here."""


def build_simulator(script=BUILD_SCRIPT):
    """Path of the built simulator (building it first when needed) and "", or None with
    the reason when it cannot be built here (no cmake or no C compiler). Any other
    failure of the build raises :class:`FirmwareBuildError` with its output: a broken
    build must not pass for a machine without the tools."""
    missing = [tool for tool in ("cmake", "cc") if shutil.which(tool) is None]
    if missing:
        return None, f"{' and '.join(missing)} not found (Debian: cmake build-essential)"
    result = subprocess.run([script], capture_output=True, text=True)
    if result.returncode != 0:
        output = (result.stdout + result.stderr).strip()
        log = os.path.join(ROOT, "build", "grblhal-sim.tmp", "build.log")
        if "build.log" in output and os.path.exists(log):
            output += "\n" + "".join(open(log, errors="replace").readlines()[-40:])
        raise FirmwareBuildError(f"{script} failed (exit {result.returncode}):\n{output}")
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
        self._lose_reports = 0
        self.lost_reports = 0

    def lose_status_reports(self, count=1):
        """Drop the next ``count`` status reports (``<...>`` lines) on their way to the
        product, as a noisy line would: the re-poll is tested on the real firmware."""
        self._lose_reports = count

    def configure(self, settings):
        """Write ``$n=value`` settings on a freshly started firmware, then restart it so
        that they are in force from power-up.

        Settings are written before any soft reset: after one, this grblHAL build hangs
        on the next setting write (SOURCE.md).
        """
        self.send([f"${n}={v}" for n, v in settings])
        time.sleep(1.0)  # let the firmware commit its EEPROM file
        self.stop()
        return self.start()

    def send(self, lines):
        """Send lines as another program would (each answered ``ok``), on a port of its own."""
        import serial
        port = serial.Serial(self.path, 115200, timeout=0.05)
        try:
            # Until the firmware answers a status request (it has booted).
            seen, deadline = b"", time.monotonic() + 10.0
            while b"<" not in seen:
                if time.monotonic() > deadline:
                    raise RuntimeError(f"grblHAL: no status report at start: {seen!r}")
                port.write(b"?")
                seen += port.read(200)
            time.sleep(0.2)
            port.reset_input_buffer()
            for text in lines:
                port.write((text + "\n").encode("ascii"))
                reply, deadline = b"", time.monotonic() + 10.0
                while not reply.endswith(b"ok\r\n") and b"error" not in reply:
                    if time.monotonic() > deadline:
                        raise RuntimeError(f"grblHAL: no reply to {text!r}: {reply!r}")
                    reply += port.read(100)
                if b"error" in reply:
                    raise RuntimeError(f"grblHAL refused {text!r}: {reply!r}")
        finally:
            port.close()

    def start(self):
        """Start (or restart) the firmware; its banner comes on the port."""
        assert self.process is None
        # What the product sent while the firmware was off is lost, as on a real line.
        while select.select([self._user_master], [], [], 0)[0]:
            os.read(self._user_master, 4096)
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
        pending = b""  # firmware output held back while a status report is to be lost
        while not self._stop.is_set():
            try:
                ready, _, _ = select.select([sim, user], [], [], 0.05)
                if user in ready:
                    data = os.read(user, 4096)
                    if data:
                        os.write(sim, data)
                if sim in ready:
                    data = os.read(sim, 4096)
                    if self._lose_reports or pending:
                        pending += data
                        data = b""
                        while b"\n" in pending:
                            line, _, pending = pending.partition(b"\n")
                            if self._lose_reports and line.startswith(b"<"):
                                self._lose_reports -= 1
                                self.lost_reports += 1
                                continue
                            data += line + b"\n"
                    if data:
                        os.write(user, data)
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
