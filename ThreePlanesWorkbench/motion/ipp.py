"""I++ DME over TCP: a small client for a live CMM, and a tiny server for tests.

Protocol (shared/docs/cmm-and-motion-notes.md): each client line carries a
five-digit tag, ``00180 PtMeas(X(75.0), Y(50.0), Z(40.0), IJK(-1,0,0))``;
the server acknowledges (``00180 &``), sends data lines
(``00180 # X(75.00000), Y(50.00000), Z(40.00000)``) and ends with
``00180 %``; an error is ``00290 ! Error(2, 1003, "cause", "No touch")``.
Lines with an ``E`` tag are server events and are logged, not answered.

:class:`IppClient` runs ``StartSession()``, ``OnPtMeasReport(X(), Y(), Z(),
IJK())`` and then one ``PtMeas`` per point. :class:`IppServer` serves
127.0.0.1 with a ``touch(point, ijk) -> (point, ijk)`` callable standing for
the machine; :func:`planes_touch` makes one that probes three planes of a
known pose (the digital twin in tests).
"""

import re
import socket
import socketserver
import threading

import numpy as np

from ThreePlanesWorkbench.errors import InputError
from ThreePlanesWorkbench.motion.driver import TrafficLog

DEFAULT_PORT = 1294
_ITEM = re.compile(r"([A-Za-z]+)\(([^()]*)\)")


class CmmError(InputError):
    """The CMM could not deliver points (error reply, no touch, lost connection)."""


def parse_items(text):
    """``"X(1.5), Y(2), IJK(0,0,1)"`` -> ``{"X": [1.5], "Y": [2.0], "IJK": [0, 0, 1]}``."""
    items = {}
    for name, args in _ITEM.findall(text):
        try:
            items[name.upper()] = [float(a) for a in args.split(",") if a.strip()]
        except ValueError:
            items[name.upper()] = args
    return items


class IppClient:
    """A synchronous I++ DME client (one command at a time, every line logged)."""

    def __init__(self, host, port=DEFAULT_PORT, timeout=30.0, log=None):
        self.name = f"ipp://{host}:{port}"
        self.log = log or TrafficLog(label="cmm ")
        self.timeout = timeout
        try:
            self.sock = socket.create_connection((host, port), timeout=timeout)
        except OSError as exc:
            raise CmmError(f"cannot connect to the CMM: {exc}", file=self.name) from None
        self.sock.settimeout(timeout)
        # small request/answer exchanges: send each command at once
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._buffer = b""
        self._tag = 0
        self.command("StartSession()")
        self.command("OnPtMeasReport(X(), Y(), Z(), IJK())")

    def _readline(self):
        while b"\n" not in self._buffer:
            try:
                chunk = self.sock.recv(4096)
            except socket.timeout:
                raise CmmError(f"no answer from the CMM within {self.timeout:g} s",
                               file=self.name) from None
            except OSError as exc:
                raise CmmError(f"connection to the CMM lost: {exc}", file=self.name) from None
            if not chunk:
                raise CmmError("the CMM closed the connection", file=self.name)
            self._buffer += chunk
        line, _, self._buffer = self._buffer.partition(b"\n")
        text = line.decode("ascii", "replace").strip()
        self.log.received(text)
        return text

    def command(self, text):
        """Send one command; return the data strings of its ``#`` lines."""
        self._tag = self._tag % 99999 + 1
        tag = f"{self._tag:05d}"
        line = f"{tag} {text}"
        self.log.sent(line)
        try:
            self.sock.sendall((line + "\r\n").encode("ascii"))
        except OSError as exc:
            raise CmmError(f"connection to the CMM lost: {exc}", file=self.name) from None
        data = []
        while True:
            reply = self._readline()
            got_tag, _, rest = reply.partition(" ")
            if got_tag != tag:
                continue  # an event (E tag) or a stale line: logged, not ours
            kind, _, payload = rest.strip().partition(" ")
            if kind == "&":
                continue
            if kind == "#":
                data.append(payload.strip())
            elif kind == "%":
                return data
            elif kind == "!":
                raise CmmError(f"the CMM refused {text!r}: {payload.strip()}", file=self.name)
            else:
                raise CmmError(f"unexpected answer {reply!r}", file=self.name)

    def measure_point(self, point, ijk):
        """``PtMeas`` at ``point`` (mm, {m}) approaching along ``-ijk``; -> (xyz, ijk)."""
        x, y, z = (float(v) for v in point)
        i, j, k = (float(v) for v in ijk)
        data = self.command(f"PtMeas(X({x:.5f}), Y({y:.5f}), Z({z:.5f}), "
                            f"IJK({i:.6f},{j:.6f},{k:.6f}))")
        if not data:
            raise CmmError("PtMeas returned no point", file=self.name)
        items = parse_items(data[-1])
        try:
            xyz = np.array([items["X"][0], items["Y"][0], items["Z"][0]], dtype=float)
        except (KeyError, IndexError, TypeError):
            raise CmmError(f"PtMeas returned no X, Y, Z: {data[-1]!r}", file=self.name) from None
        normal = np.array(items["IJK"], dtype=float) if len(items.get("IJK", [])) == 3 else \
            np.array([i, j, k])
        return xyz, normal

    def close(self):
        try:
            self.command("EndSession()")
        except CmmError:
            pass
        self.sock.close()


# -- a tiny server standing for a CMM ------------------------------------------------------
class IppServer:
    """Serve I++ on 127.0.0.1 (port 0 = any free port): ``with IppServer(touch) as s: s.port``.

    ``touch(point, ijk)`` returns the touched ``(point, ijk)`` or raises
    :class:`CmmError` (answered as ``! Error(...)``). ``errors`` maps a PtMeas
    count (1-based) to an error text, for fault tests.
    """

    def __init__(self, touch, port=0, errors=None):
        self.touch = touch
        self.errors = dict(errors or {})
        self.measured = 0
        outer = self

        class Handler(socketserver.StreamRequestHandler):
            def handle(self):
                for raw in self.rfile:
                    line = raw.decode("ascii", "replace").strip()
                    if not line:
                        continue
                    tag, _, command = line.partition(" ")
                    replies = ["&"] + outer._answer(command.strip())
                    # one write per answer: no Nagle / delayed-ACK stall between its lines
                    self.wfile.write("".join(f"{tag} {r}\r\n" for r in replies).encode())
                    self.wfile.flush()

        self._server = socketserver.ThreadingTCPServer(("127.0.0.1", port), Handler)
        self._server.daemon_threads = True
        self.port = self._server.server_address[1]
        self._thread = None

    def _answer(self, command):
        name = command.split("(", 1)[0]
        if name == "PtMeas":
            self.measured += 1
            if self.measured in self.errors:
                return [f'! Error(2, 1003, "PtMeas", "{self.errors[self.measured]}")']
            items = parse_items(command[len("PtMeas"):].strip()[1:-1])
            try:
                point = [items["X"][0], items["Y"][0], items["Z"][0]]
                xyz, ijk = self.touch(np.array(point), np.array(items["IJK"]))
            except CmmError as exc:
                return [f'! Error(2, 1003, "PtMeas", "{exc.message}")']
            except (KeyError, IndexError, TypeError, ValueError):
                return ['! Error(2, 0008, "PtMeas", "Bad argument")']
            return [f"# X({xyz[0]:.5f}), Y({xyz[1]:.5f}), Z({xyz[2]:.5f}), "
                    f"IJK({ijk[0]:.6f},{ijk[1]:.6f},{ijk[2]:.6f})", "%"]
        if name in ("StartSession", "EndSession", "OnPtMeasReport", "ClearAllErrors"):
            return ["%"]
        return [f'! Error(2, 0500, "{name}", "Unsupported command")']

    def __enter__(self):
        self._thread = threading.Thread(target=self._server.serve_forever, daemon=True,
                                        name="tp-ipp-server")
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._server.shutdown()
        self._server.server_close()


def planes_touch(mTp_now, plane_normals, noise_mm=0.0, rng=None, max_travel=10.0):
    """A ``touch`` for :class:`IppServer`: planes through the origin of {p} with outward
    normals ``plane_normals`` (3, 3) in {p}, at the platform frame ``mTp_now()`` (4, 4).

    The probe moves from the commanded point along ``-ijk`` (or back along
    ``+ijk``) to the plane whose normal is closest to ``ijk``; beyond
    ``max_travel`` mm it reports "No touch".
    """
    rng = rng or np.random.default_rng()

    def touch(point, ijk):
        mTp = mTp_now()
        normals = plane_normals @ mTp[:3, :3].T
        ijk = np.asarray(ijk, dtype=float) / np.linalg.norm(ijk)
        n = normals[int(np.argmax(normals @ ijk))]
        distance = (point - mTp[:3, 3]) @ n          # signed distance above the plane
        travel = distance / (ijk @ n)
        if abs(travel) > max_travel:
            raise CmmError("No touch")
        hit = point - travel * ijk + rng.normal(0.0, noise_mm, 3)
        return hit, n

    return touch
