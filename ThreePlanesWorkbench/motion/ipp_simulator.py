"""A CMM that speaks I++ DME as the 1.4.3 specification says, on 127.0.0.1 (tests, rehearsals).

:class:`SimulatedCmm` is the machine: homed or not, an error state held until
``ClearAllErrors()`` (across connections, as a real controller holds it), a
set of tools with their ball radii, the probe's centre position, and the part:
a :class:`CornerPart` (the material inside the three planes of the robot's
end-effector, at the pose the robot stands in now). :class:`IppServer` serves
it over TCP, one session per connection.

What it does as the specification says (section numbers of I++ DME 1.4.3):

- 6.3.2.1: no motion (GoTo, PtMeas, ChangeTool) before it is homed; ``IsHomed()``
  answers ``IsHomed(0|1)``, ``Home()`` homes it (the probe goes to
  ``home_position``).
- 6.3.2.13 PtMeas: a straight move from where the probe is to the approach
  point (nominal + ``approach`` along IJK), a search opposite IJK (``approach
  + search``), on contact the centre of the tool's ball is latched and
  reported (plus noise), then the retract (``retract`` >= 0 along IJK from the
  contact, else back to the approach point). Moves are straight lines: a
  move whose ball comes into the material stops there with 2504 "Collision".
- 6.3.2.6 OnPtMeasReport: PtMeas reports the items asked for, in that order
  (X, Y, Z, IJK the contact normal, ER the ball radius; ER is left out when
  ``report_er`` is False). ``GetProp(Tool.AvrRadius())`` gives the ball's
  radius unless ``avr_radius`` is False (then 0510 "Bad property").
- 8.2: an error of severity >= 2 leaves every command but ClearAllErrors,
  EndSession and GetErrStatusE answered with 0514 "Use ClearAllErrors to
  continue"; a second StartSession in a session is 0008 "Protocol error".
- 6.3.1 AbortE(): answered at once (counted in ``aborts``).
- Events: each motion command's position is reported by an ``E0000`` line
  between its ``&`` and its ``%`` (after the data line of a PtMeas).

Faults for tests (``faults``, keyed by the 1-based PtMeas count):
``{7: "1006"}`` answers PtMeas 7 with that error after the approach (1006
"Surface not found", 1003 "No touch", ...), ``"estop"`` sends the event
``E0000 ! Error(3, 0500, ...)`` "Emergency stop", ``"silence"`` never answers
that PtMeas, ``"drop"`` closes the connection. A key naming a command
(``{"EnumTools": "0500"}``) answers the next such command with that error, once.
"""

import socketserver
import threading

import numpy as np

from ThreePlanesWorkbench.motion.ipp_response import Named, ResponseSyntaxError, parse_data

#: Text and severity of the errors the simulator raises (I++ DME 1.4 error table).
ERRORS = {"0008": (3, "Protocol error"), "0500": (3, "Emergency stop"),
          "0501": (3, "Unsupported command"), "0508": (3, "Bad context"),
          "0509": (3, "Bad argument"), "0510": (3, "Bad property"),
          "0514": (2, "Use ClearAllErrors to continue"), "1003": (2, "No touch"),
          "1006": (2, "Surface not found"), "1502": (3, "Tool not found"),
          "2504": (3, "Collision")}
#: Sampling step along a move for the collision test, mm: the distance to the
#: material changes by at most the step between samples (it is 1-Lipschitz).
STEP_MM = 0.05


class CornerPart:
    """The material of a convex corner, ``{x : N (x - o) <= 0}``, at the pose the robot
    stands in: ``frame()`` -> mTp (4, 4) (origin o = the corner, in {m}),
    ``plane_normals`` (3, 3) the outward normals in {p}."""

    def __init__(self, frame, plane_normals):
        self.frame = frame
        self.plane_normals = np.asarray(plane_normals, dtype=float)
        self.refresh()

    def refresh(self):
        """Look where the robot stands now (once per command: it does not move while the
        CMM works); :attr:`mTp` is that pose."""
        self.mTp = np.asarray(self.frame(), dtype=float)
        normals = self.plane_normals @ self.mTp[:3, :3].T
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        self._now = self.mTp[:3, 3], normals
        # the edge of faces k and k+1, pointing into the material of the third face
        edges = np.cross(normals, np.roll(normals, -1, axis=0))
        edges /= np.linalg.norm(edges, axis=1, keepdims=True)
        third = np.roll(normals, -2, axis=0)
        self._edges = np.where(np.einsum("ij,ij->i", third, edges)[:, None] > 0, -edges, edges)

    def now(self):
        return self._now

    def nearest(self, points):
        """For points (n, 3): distance to the material (0 inside) and the unit
        direction from the nearest material point to each point (the contact normal)."""
        corner, normals = self.now()
        x = np.atleast_2d(points) - corner
        heights = x @ normals.T                                    # (n, 3)
        candidates = [np.zeros_like(x)]                            # the apex
        for k in range(3):
            # the face: the foot on plane k, kept when it lies inside the other two
            foot = x - heights[:, k:k + 1] * normals[k]
            others = [j for j in range(3) if j != k]
            inside = np.all(foot @ normals[others].T <= 1e-12, axis=1)
            candidates.append(np.where(inside[:, None], foot, np.inf))
            edge = self._edges[k]
            candidates.append(np.maximum(x @ edge, 0.0)[:, None] * edge)
        candidates = np.stack(candidates)                          # (7, n, 3)
        gaps = np.linalg.norm(x[None] - candidates, axis=2)
        best = np.argmin(gaps, axis=0)
        rows = np.arange(len(x))
        nearest = candidates[best, rows]
        distance = gaps[best, rows]
        inside = np.all(heights <= 0.0, axis=1)
        distance[inside] = 0.0
        with np.errstate(invalid="ignore", divide="ignore"):
            direction = (x - nearest) / distance[:, None]
        return distance, direction


class SimulatedCmm:
    """The machine's state, shared by every connection (see the module docstring).

    ``part``: :class:`CornerPart`; ``tools``: ``{name: ball radius}``; ``tool``: the
    active one; ``homed``: the state at power-on; ``home_position`` (3,): where
    Home() leaves the probe centre (and where it stands when homed at start);
    ``noise_mm``: 1 sigma per coordinate of a latched centre.
    """

    def __init__(self, part, tools=None, tool="Probe1", homed=True, home_position=(0, 0, 0),
                 noise_mm=0.0, seed=0, report_er=True, avr_radius=True, faults=None,
                 approach=4.0, search=8.0, retract=2.0):
        self.part = part
        self.tools = dict(tools or {"Probe1": 1.5})
        self.tool = tool
        self.homed = homed
        self.home_position = np.asarray(home_position, dtype=float)
        self.position = self.home_position.copy()
        self.noise_mm = noise_mm
        self.rng = np.random.default_rng(seed)
        self.report_er = report_er
        self.avr_radius = avr_radius
        self.faults = dict(faults or {})
        self.params = {"Approach": float(approach), "Search": float(search),
                       "Retract": float(retract)}
        self.error = None          # (code, severity, text) held until ClearAllErrors
        self.pt_meas_count = 0
        self.aborts = 0            # AbortE() commands received
        self.collisions = []       # (start, end, where) of every move that hit the part
        self.moves = []            # (start, end, mTp) of every straight move made
        self.lock = threading.RLock()

    @property
    def radius(self):
        return self.tools[self.tool]

    # -- motion ---------------------------------------------------------------------------
    def _first_hit(self, start, end, limit):
        """The first sample of the straight move where the ball is closer than ``limit``
        to the material, as (fraction, point), or None."""
        length = np.linalg.norm(end - start)
        steps = max(1, int(np.ceil(length / STEP_MM)))
        t = np.linspace(0.0, 1.0, steps + 1)
        points = start + t[:, None] * (end - start)
        distance, _ = self.part.nearest(points)
        hits = np.nonzero(distance < limit)[0]
        if len(hits) == 0:
            return None
        return t[hits[0]], points[hits[0]], points[max(hits[0] - 1, 0)]

    def move(self, target):
        """Straight move of the ball's centre; on a collision the probe stops just before
        it hit (where the last free sample was) and the error is raised (2504)."""
        start, target = self.position.copy(), np.asarray(target, dtype=float)
        hit = self._first_hit(start, target, self.radius - 1e-6)
        if hit is not None:
            self.position = hit[2]
            self.moves.append((start, hit[2], self.part.mTp))
            self.collisions.append((start, target, hit[1]))
            raise SimulatorError("2504")
        self.position = target
        self.moves.append((start, target, self.part.mTp))

    def search(self, start, direction, length):
        """Move from ``start`` along ``direction`` until the ball touches the material
        (at most ``length``); returns the contact centre or None (the probe at the end)."""
        end = start + length * direction
        hit = self._first_hit(start, end, self.radius)
        if hit is None:
            self.position = end
            self.moves.append((start, end, self.part.mTp))
            return None
        # the last free sample and the first touching one bracket the contact: bisect
        lo = max(0.0, hit[0] - STEP_MM / max(length, 1e-12))
        hi = hit[0]
        for _ in range(40):   # 0.05 mm / 2^40: far below a nanometre
            mid = 0.5 * (lo + hi)
            d, _ = self.part.nearest(start + mid * length * direction)
            lo, hi = (mid, hi) if d[0] > self.radius else (lo, mid)
        contact = start + lo * length * direction
        self.position = contact
        self.moves.append((start, contact, self.part.mTp))
        return contact


class SimulatorError(Exception):
    """An I++ error the simulator answers with (code from :data:`ERRORS`)."""

    def __init__(self, code, detail=""):
        super().__init__(code)
        self.code = code
        self.detail = detail


def _num(v):
    return f"{float(v):.5f}"


class _Connection:
    """One client's session on the machine."""

    def __init__(self, cmm):
        self.cmm = cmm
        self.in_session = False
        self.report = ["X", "Y", "Z"]

    def answer(self, tag, text):
        """The lines answering one command: a list of strings, ``"drop"`` or ``"silence"``."""
        cmm = self.cmm
        with cmm.lock:
            cmm.part.refresh()
            try:
                values = parse_data(text)
                if len(values) != 1 or not isinstance(values[0], Named):
                    raise SimulatorError("0509", "not a command")
                command = values[0]
                lines = self._run(tag, command)
            except ResponseSyntaxError:
                lines = [self._error_line(tag, text, "0509")]
            except SimulatorError as exc:
                lines = [self._error_line(tag, text, exc.code, exc.detail)]
        if isinstance(lines, str):
            return lines
        return [f"{tag} &"] + [line if line.startswith("E") else f"{tag} {line}"
                               for line in lines] + [f"{tag} %"]

    def _error_line(self, tag, text, code, detail=""):
        severity, message = ERRORS[code]
        if severity >= 2:
            self.cmm.error = (code, severity, message)
        message = f"{message}: {detail}" if detail else message
        return f"! Error({severity}, {code}, \"{tag} {text}\", \"{message}\")"

    def _position_event(self):
        x, y, z = self.cmm.position
        return f"E0000 # GoTo(X({_num(x)}), Y({_num(y)}), Z({_num(z)}))"

    def _run(self, tag, command):
        cmm, name, args = self.cmm, command.name, command.args
        if name == "StartSession":
            if cmm.error:
                raise SimulatorError("0514")
            if self.in_session:
                raise SimulatorError("0008", "a session is open already")
            self.in_session = True
            self.report = ["X", "Y", "Z"]
            return []
        if name == "EndSession":
            self.in_session = False
            return []
        if name == "ClearAllErrors":
            cmm.error = None
            return []
        if name == "AbortE":  # a fast command: stops whatever the machine is doing
            cmm.aborts += 1
            return []
        if name == "GetErrStatusE":
            return [f"# ErrStatus({1 if cmm.error else 0})"]
        if not self.in_session:
            raise SimulatorError("0508", "no session (StartSession first)")
        if cmm.error:
            raise SimulatorError("0514")
        if name in cmm.faults:
            raise SimulatorError(cmm.faults.pop(name))
        if name == "IsHomed":
            return [f"# IsHomed({int(cmm.homed)})"]
        if name == "Home":
            cmm.homed = True
            cmm.position = cmm.home_position.copy()
            return [self._position_event()]
        if name == "GetDMEVersion":
            return ['# DMEVersion("1.4")']
        if name == "EnumTools":
            return [f'# "{t}"' for t in cmm.tools]
        if name == "GetProp":
            return ["# " + ", ".join(self._property(a) for a in args)]
        if name == "SetProp":
            for a in args:
                key = a.name.rsplit(".", 1)[-1] if isinstance(a, Named) else None
                if not a.name.startswith("Tool.PtMeasPar.") or key not in cmm.params or \
                        len(a.args) != 1:
                    raise SimulatorError("0510", str(a))
                cmm.params[key] = float(a.args[0])
            return []
        if name == "OnPtMeasReport":
            self.report = [a.name for a in args if isinstance(a, Named)]
            return []
        if name == "Get":
            items = [a.name for a in args if isinstance(a, Named)]
            if not set(items) <= {"X", "Y", "Z"}:
                raise SimulatorError("0510", ", ".join(items))
            return ["# " + ", ".join(f"{a}({_num(cmm.position['XYZ'.index(a)])})"
                                     for a in items)]
        if name in ("GoTo", "PtMeas", "ChangeTool") and not cmm.homed:
            raise SimulatorError("0508", "the machine is not homed")
        if name == "ChangeTool":
            if len(args) != 1 or args[0] not in cmm.tools:
                raise SimulatorError("1502", str(args[0]) if args else "")
            cmm.tool = args[0]
            return []
        if name == "GoTo":
            target = self._xyz(args, cmm.position)
            self._check_standing()
            cmm.move(target)
            return [self._position_event()]
        if name == "PtMeas":
            return self._pt_meas(args)
        raise SimulatorError("0501", name)

    def _property(self, item):
        cmm = self.cmm
        if not isinstance(item, Named):
            raise SimulatorError("0510", str(item))
        if item.name == "Tool.Name":
            return f'Tool.Name("{cmm.tool}")'
        if item.name == "Tool.AvrRadius" and cmm.avr_radius:
            return f"Tool.AvrRadius({_num(cmm.radius)})"
        key = item.name.rsplit(".", 1)[-1]
        if item.name.startswith("Tool.PtMeasPar.") and key in cmm.params:
            return f"{item.name}({_num(cmm.params[key])})"
        raise SimulatorError("0510", item.name)

    @staticmethod
    def _xyz(args, default):
        values = {a.name: a.args for a in args if isinstance(a, Named)}
        out = np.array(default, dtype=float)
        for k, axis in enumerate("XYZ"):
            if axis in values:
                if len(values[axis]) != 1 or not isinstance(values[axis][0], float):
                    raise SimulatorError("0509", axis)
                out[k] = float(values[axis][0])
        return out

    def _check_standing(self):
        """The robot may have moved the part into the standing probe."""
        distance, _ = self.cmm.part.nearest(self.cmm.position)
        if distance[0] < self.cmm.radius - 1e-6:
            self.cmm.collisions.append((self.cmm.position, self.cmm.position,
                                        self.cmm.position))
            raise SimulatorError("2504", "the part moved into the probe")

    def _pt_meas(self, args):
        cmm = self.cmm
        values = {a.name: a.args for a in args if isinstance(a, Named)}
        if not {"X", "Y", "Z", "IJK"} <= set(values) or len(values["IJK"]) != 3:
            raise SimulatorError("0509", "PtMeas needs X(), Y(), Z(), IJK()")
        nominal = self._xyz(args, cmm.position)
        ijk = np.array([float(v) for v in values["IJK"]])
        if not np.linalg.norm(ijk) > 0:
            raise SimulatorError("0509", "IJK of no length")
        ijk /= np.linalg.norm(ijk)
        cmm.pt_meas_count += 1
        fault = cmm.faults.get(cmm.pt_meas_count)
        if fault in ("silence", "drop"):
            return fault
        self._check_standing()
        approach_point = nominal + cmm.params["Approach"] * ijk
        cmm.move(approach_point)
        if fault == "estop":
            cmm.error = ("0500", 3, "Emergency stop")
            return ['E0000 ! Error(3, 0500, "", "Emergency stop")']
        if fault:
            raise SimulatorError(fault)
        contact = cmm.search(approach_point, -ijk, cmm.params["Approach"] + cmm.params["Search"])
        if contact is None:
            raise SimulatorError("1003")
        _, normal = cmm.part.nearest(contact)
        latched = contact + cmm.rng.normal(0.0, cmm.noise_mm, 3)
        retract = cmm.params["Retract"]
        cmm.move(contact + retract * ijk if retract >= 0 else approach_point)
        items = []
        for item in self.report:
            if item in ("X", "Y", "Z"):
                items.append(f"{item}({_num(latched['XYZ'.index(item)])})")
            elif item == "IJK":
                items.append("IJK(" + ",".join(_num(v) for v in normal[0]) + ")")
            elif item == "ER" and cmm.report_er:
                items.append(f"ER({_num(cmm.radius)})")
        return ["# " + ", ".join(items), self._position_event()]


class IppServer:
    """Serve a :class:`SimulatedCmm` on 127.0.0.1 (port 0 = any free port):
    ``with IppServer(cmm) as server: server.port``."""

    def __init__(self, cmm, port=0):
        self.cmm = cmm
        outer = self

        class Handler(socketserver.StreamRequestHandler):
            def handle(self):
                connection = _Connection(outer.cmm)
                for raw in self.rfile:
                    line = raw.decode("ascii", "replace").strip()
                    if not line:
                        continue
                    tag, _, command = line.partition(" ")
                    replies = connection.answer(tag, command.strip())
                    if replies == "drop":
                        return
                    if replies == "silence":
                        self.wfile.write(f"{tag} &\r\n".encode())
                        self.wfile.flush()
                        continue
                    # one write per answer: no Nagle / delayed-ACK stall between its lines
                    self.wfile.write("".join(r + "\r\n" for r in replies).encode())
                    self.wfile.flush()

        self._server = socketserver.ThreadingTCPServer(("127.0.0.1", port), Handler)
        self._server.daemon_threads = True
        self.port = self._server.server_address[1]
        self._thread = None

    def __enter__(self):
        self._thread = threading.Thread(target=self._server.serve_forever, daemon=True,
                                        name="tp-ipp-server")
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._server.shutdown()
        self._server.server_close()


__all__ = ["CornerPart", "SimulatedCmm", "IppServer", "ERRORS"]
