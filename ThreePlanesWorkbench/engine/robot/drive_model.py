"""The drive model of each motor: where its carriage really is for a commanded displacement.

A ball-screw track does not put its carriage exactly where the controller
says. Per motor i, with the commanded displacement ``h`` (mm from home) and
``up`` = 1 when the motor's last motion was positive, 0 when negative,

    carriage_i(h) = h + s_i h
                    + sum_k [a_ik sin(2 pi k h / p) + b_ik (cos(2 pi k h / p) - 1)]
                    + o_i up,

- ``s_i`` the scale error (lead or steps/mm; 1e-3 is 0.1 %),
- ``a_ik, b_ik`` (mm) the periodic lead error at the screw pitch ``p`` (mm),
  k = 1 and, as an option, k = 2 (the second harmonic),
- ``o_i`` (mm) the backlash: the carriage after a positive motion stands
  ``o_i`` farther along than after a negative one.

Every term is zero at home: SPEC.md section 2 has home reached moving in the
negative direction of every track, and the base frame is the platform frame
there, so ``carriage(0, up=0) = 0`` keeps bTp(home) = I exactly.

Motion order: the direction of a motor's last motion follows from the rows
of a motors CSV in the order they were driven (SPEC.md section 2), starting
from home reached moving negative: :func:`last_directions`. A motor that
does not move between two rows keeps its direction.

The parameters JSON keeps the model under the added key ``drive_model``
(:meth:`DriveModel.to_dict`); readers that do not know it see the geometry.
"""

from dataclasses import dataclass

import numpy as np

from ThreePlanesWorkbench.core.units import LINKS

#: Newton iterations of the inverse (the drive is within 1e-3 of the identity).
INVERSE_ITERATIONS = 8
#: A carriage target this close (mm) to the previous one is no move: rounding of a
#: pose written and read again (home's inverse kinematics is 1e-13, not 0).
STILL_MM = 1e-7


def last_directions(h):
    """``up`` (K, 6): 1.0 where each motor's last motion before row k was positive.

    ``h`` (K, 6) commanded displacements in the order driven, starting from
    home reached moving negative (the state before row 0 is h = 0, up = 0).
    """
    h = np.atleast_2d(np.asarray(h, dtype=float))
    previous = np.vstack([np.zeros((1, h.shape[1])), h[:-1]])
    step = np.sign(h - previous)
    up = np.zeros_like(h)
    state = np.zeros(h.shape[1])
    for k in range(len(h)):
        state = np.where(step[k] > 0, 1.0, np.where(step[k] < 0, 0.0, state))
        up[k] = state
    return up


@dataclass
class DriveModel:
    """Drive errors of the six motors (see module docstring for the formula).

    ``pitch_mm`` the screw pitch p; ``scale`` (6,); ``sin``, ``cos`` (6, H) mm
    with H = 1 or 2 harmonics; ``backlash`` (6,) mm.
    """

    pitch_mm: float
    scale: np.ndarray
    sin: np.ndarray
    cos: np.ndarray
    backlash: np.ndarray

    def __post_init__(self):
        self.pitch_mm = float(self.pitch_mm)
        if not (np.isfinite(self.pitch_mm) and self.pitch_mm > 0):
            raise ValueError(f"drive model: the screw pitch must be positive, "
                             f"not {self.pitch_mm!r} mm")
        self.scale = np.array(self.scale, dtype=float).reshape(LINKS)
        self.sin = np.array(self.sin, dtype=float).reshape(LINKS, -1)
        self.cos = np.array(self.cos, dtype=float).reshape(self.sin.shape)
        self.backlash = np.array(self.backlash, dtype=float).reshape(LINKS)

    @classmethod
    def zero(cls, pitch_mm, harmonics=1):
        return cls(pitch_mm, np.zeros(LINKS), np.zeros((LINKS, harmonics)),
                   np.zeros((LINKS, harmonics)), np.zeros(LINKS))

    @property
    def harmonics(self):
        return self.sin.shape[1]

    # -- vector form: per motor scale, sin_1..H, cos_1..H, backlash -----------------
    @property
    def per_motor(self):
        """Unknowns per motor: 2 + 2 H."""
        return 2 + 2 * self.harmonics

    def to_vector(self):
        return np.hstack([self.scale[:, None], self.sin, self.cos,
                          self.backlash[:, None]]).ravel()

    @classmethod
    def from_vector(cls, vector, pitch_mm, harmonics):
        v = np.asarray(vector, dtype=float).reshape(LINKS, 2 + 2 * harmonics)
        return cls(pitch_mm, v[:, 0], v[:, 1:1 + harmonics], v[:, 1 + harmonics:1 + 2 * harmonics],
                   v[:, -1])

    def labels(self):
        """The unknowns in words, in vector order."""
        out = []
        for i in range(LINKS):
            out.append(f"motor {i + 1} scale")
            for kind in ("sin", "cos"):
                out += [f"motor {i + 1} lead error {kind} {k + 1}x pitch"
                        for k in range(self.harmonics)]
            out.append(f"motor {i + 1} backlash")
        return out

    # -- the map --------------------------------------------------------------------
    def _phases(self, h):
        k = np.arange(1, self.harmonics + 1)
        return 2.0 * np.pi * np.asarray(h, dtype=float)[..., None] * k / self.pitch_mm

    def carriage(self, h, up):
        """Carriage displacements (..., 6) mm for commands ``h`` and directions ``up``."""
        h = np.asarray(h, dtype=float)
        phase = self._phases(h)
        periodic = (np.sum(self.sin * np.sin(phase), axis=-1)
                    + np.sum(self.cos * (np.cos(phase) - 1.0), axis=-1))
        return h * (1.0 + self.scale) + periodic + self.backlash * up

    def slope(self, h):
        """d carriage / d h (..., 6)."""
        phase = self._phases(h)
        k = np.arange(1, self.harmonics + 1) * 2.0 * np.pi / self.pitch_mm
        return 1.0 + self.scale + np.sum(k * (self.sin * np.cos(phase)
                                              - self.cos * np.sin(phase)), axis=-1)

    def columns(self, h, up):
        """d carriage_i / d(motor i's unknowns) (..., 6, per_motor), vector order."""
        h = np.asarray(h, dtype=float)
        phase = self._phases(h)
        up = np.broadcast_to(np.asarray(up, dtype=float), h.shape)
        return np.concatenate([h[..., None], np.sin(phase), np.cos(phase) - 1.0,
                               up[..., None]], axis=-1)

    def commands_for(self, carriage, start=None, up=None):
        """Commands (K, 6) that put the carriages at ``carriage`` (K, 6), driven in row order.

        Sequence aware: row k's direction is that of its carriage target from
        row k-1's; row 0's from where the robot stands: ``start`` (6,) its last
        commanded displacements (default home, 0) and ``up`` (6,) the
        directions of its last motions (1 positive, 0 negative, NaN unknown;
        default 0: home is reached moving negative). A motor of unknown
        direction stands somewhere within its backlash: its direction is that
        of its target from that band. A motor whose target does not change (by
        more than :data:`STILL_MM`) keeps its command. Newton's method on the
        drive's map per motor. Returns ``(commands, consistent)``,
        ``consistent`` (K, 6) False where the command found moves the other way
        than assumed (a move shorter than the backlash: no single move reaches
        it) or where a motor that does not move has an unknown direction.
        """
        target = np.atleast_2d(np.asarray(carriage, dtype=float))
        commands = np.zeros_like(target)
        consistent = np.ones(target.shape, dtype=bool)
        previous_command = (np.zeros(target.shape[1]) if start is None
                            else np.array(start, dtype=float).reshape(target.shape[1]))
        up = (np.zeros(target.shape[1]) if up is None
              else np.array(up, dtype=float).reshape(target.shape[1]))
        previous_target = self.carriage(previous_command, np.nan_to_num(up))
        for k in range(len(target)):
            change = target[k] - previous_target
            move = np.where(np.abs(change) > STILL_MM, np.sign(change), 0.0)
            unknown = np.isnan(up)
            if np.any(unknown):
                ends = np.stack([self.carriage(previous_command, 0.0),
                                 self.carriage(previous_command, 1.0)])
                band = np.where(target[k] > ends.max(axis=0) + STILL_MM, 1.0,
                                np.where(target[k] < ends.min(axis=0) - STILL_MM, -1.0, 0.0))
                move = np.where(unknown, band, move)
            undetermined = unknown & (move == 0)
            up = np.where(move > 0, 1.0, np.where(move < 0, 0.0, up))
            known_up = np.nan_to_num(up)
            c = target[k] - self.backlash * known_up
            for _ in range(INVERSE_ITERATIONS):
                c = c - (self.carriage(c, known_up) - target[k]) / self.slope(c)
            c = np.where(move == 0, previous_command, c)
            consistent[k] = (((move == 0) & ~undetermined)
                             | (np.sign(c - previous_command) == move))
            commands[k] = c
            previous_target, previous_command = target[k], c
        return commands, consistent

    # -- JSON -----------------------------------------------------------------------
    def to_dict(self):
        return {"pitch_mm": repr_float(self.pitch_mm),
                "motors": [{"scale": repr_float(self.scale[i]),
                            "lead_sin_mm": [repr_float(v) for v in self.sin[i]],
                            "lead_cos_mm": [repr_float(v) for v in self.cos[i]],
                            "backlash_mm": repr_float(self.backlash[i])} for i in range(LINKS)],
                "formula": "carriage = h (1 + scale) + sum_k lead_sin[k] sin(2 pi (k+1) h / "
                           "pitch) + lead_cos[k] (cos(2 pi (k+1) h / pitch) - 1) + backlash "
                           "(after a positive motion); mm"}

    @classmethod
    def from_dict(cls, data):
        """The model of a parameters JSON's ``drive_model`` key; ValueError when malformed."""
        try:
            motors = data["motors"]
            if len(motors) != LINKS:
                raise ValueError(f"drive_model: expected {LINKS} motors, found {len(motors)}")
            return cls(data["pitch_mm"], [m["scale"] for m in motors],
                       [m["lead_sin_mm"] for m in motors], [m["lead_cos_mm"] for m in motors],
                       [m["backlash_mm"] for m in motors])
        except (KeyError, TypeError) as exc:
            raise ValueError(f"drive_model: malformed ({exc})") from None


def repr_float(value):
    """A JSON float that round-trips on numpy 1 and 2 alike."""
    return float(repr(float(value)))


__all__ = ["DriveModel", "last_directions"]
