"""Nominal robot parameters from the geometry of a CAD model, and the checks that make them usable.

The CAD model gives, per link i, in the document's frame {d} (mm): the
platform joint centre, the carriage joint centre with the motor at home,
two points of the track's line (its ends when the track has ends), two
limits of the carriage's travel when they are picked, and the link length
when the model states it. :func:`define_robot` turns them into the SPEC's
parameters in the platform frame {p} at home, which is the base frame
(SPEC.md section 1), given the platform frame dTp (4, 4) that the three
planes define in the document: ``x_p = inverse(dTp) . x_d``.

- ``u_i`` is the unit vector along the track's line that points from the
  carriage joint toward the platform joint's side, ``(P_i - B_i) . u_i > 0``
  (a CAD model's edges and cylinder axes run either way; this does not
  depend on how the file happens to orient them), the other way when the
  link is ``reversed``;
- ``stroke_i = [h_min, h_max]`` (mm): the track's ends (or the picked
  limits) projected on ``u_i`` from B_i;
- ``l_i`` is the stated length, or ``|P_i - B_i|`` when there is none.

Checks, each reported against the link that fails (:class:`LinkProblem`):

- ``on track``: B_i within ``on_track_tolerance`` (mm) of its track's line,
  and the home position (h = 0) within the stroke;
- ``closure``: ``| |P_i - B_i| - l_i |`` within ``closure_tolerance`` (mm);
- ``distinct``: no two links with the same carriage joint (two carriages
  cannot be at one place; coincident platform joints are a design some
  robots have and are allowed);
- ``conditioning``: the condition number of the scaled 6x6 inverse
  Jacobian at home (:func:`kinematics.jacobian_condition`) is at most
  :data:`JACOBIAN_CONDITION_ERROR` (a warning above
  :data:`JACOBIAN_CONDITION_WARNING`); the
  links named are those of the Jacobian's nearly dependent combinations.

No FreeCAD here: the document layer reads the geometry, this module does the math.
"""

from dataclasses import dataclass, field

import numpy as np

from ThreePlanesWorkbench.core.units import LINKS
from ThreePlanesWorkbench.engine.measure.rotations import invert_transform
from ThreePlanesWorkbench.engine.robot import kinematics
from ThreePlanesWorkbench.engine.robot.params import RobotParameters

#: Default tolerances (mm): B off its track's line; home closure |P - B| - l;
#: two carriage joints closer than this are the same point.
ON_TRACK_TOLERANCE_MM = 1e-3
CLOSURE_TOLERANCE_MM = 1e-3
DISTINCT_TOLERANCE_MM = 1e-3
#: Conditioning of the scaled inverse Jacobian at home: warn above, refuse above.
JACOBIAN_CONDITION_WARNING = 100.0
JACOBIAN_CONDITION_ERROR = 1e4
#: A link takes part in the weak combinations when its share of them is at least this
#: fraction of the largest link's share.
WEAK_LINK_SHARE = 0.3


@dataclass
class LinkGeometry:
    """What the CAD model says of one link, in the document frame {d} (mm).

    ``track`` (2, 3): two points of the track's line, its ends unless
    ``limits`` (2, 3) are given (then they bound the stroke, projected on the
    line). ``length`` is None when the link length is the joints' distance at
    home; ``reversed`` makes u point away from the platform joint's side.
    """

    platform: np.ndarray
    carriage: np.ndarray
    track: np.ndarray
    length: float = None
    limits: np.ndarray = None
    reversed: bool = False

    def __post_init__(self):
        self.platform = np.asarray(self.platform, dtype=float).reshape(3)
        self.carriage = np.asarray(self.carriage, dtype=float).reshape(3)
        self.track = np.asarray(self.track, dtype=float).reshape(2, 3)
        if self.limits is not None:
            self.limits = np.asarray(self.limits, dtype=float).reshape(2, 3)
        if self.length is not None:
            self.length = float(self.length)


@dataclass
class LinkProblem:
    """A failed check: ``link`` 1..6, ``check`` (see the module), ``message`` in words."""

    link: int
    check: str
    message: str
    severity: str = "error"  # or "warning": the nominal is still usable

    def __str__(self):
        return f"link {self.link}: {self.message}"


@dataclass
class RobotDefinition:
    """The outcome of :func:`define_robot`.

    ``params`` is the nominal (None when an error-level check failed);
    ``problems`` every failed check; per link (6,): ``track_offset`` (mm, B
    from its track's line), ``closure`` (mm, |P - B| - l), and the robot's
    ``condition`` at home (NaN when it could not be computed).
    """

    params: RobotParameters = None
    problems: list = field(default_factory=list)
    track_offset: np.ndarray = None
    closure: np.ndarray = None
    condition: float = float("nan")

    @property
    def errors(self):
        return [p for p in self.problems if p.severity == "error"]

    @property
    def warnings(self):
        return [p for p in self.problems if p.severity == "warning"]

    def problems_of(self, link):
        """The problems of link ``link`` (1..6)."""
        return [p for p in self.problems if p.link == link]


def to_platform_frame(dTp, points):
    """Points (..., 3) of {d} in the platform frame {p} of ``dTp`` (4, 4)."""
    pTd = invert_transform(np.asarray(dTp, dtype=float))
    return np.asarray(points, dtype=float) @ pTd[:3, :3].T + pTd[:3, 3]


def track_axis(P, B, track, limits=None, reversed=False):
    """``(u (3,), (h_min, h_max), offset)`` of one link, in the frame its points are given in.

    ``u`` is the unit direction of ``track`` (2, 3) pointing toward the
    platform joint's side (away from it when ``reversed``); the stroke is
    ``track`` (or ``limits`` (2, 3)) projected on u from B (mm); ``offset`` is
    B's distance from the track's line (mm). The track's two points must differ.
    """
    track = np.asarray(track, dtype=float)
    u = (track[1] - track[0]) / np.linalg.norm(track[1] - track[0])
    if ((np.asarray(P) - B) @ u < 0) != bool(reversed):
        u = -u
    off = B - track[0]
    offset = float(np.linalg.norm(off - (off @ u) * u))
    ends = track if limits is None else np.asarray(limits, dtype=float)
    lo, hi = np.sort((ends - B) @ u)
    return u, (float(lo), float(hi)), offset


def define_robot(links, dTp, on_track_tolerance=ON_TRACK_TOLERANCE_MM,
                 closure_tolerance=CLOSURE_TOLERANCE_MM,
                 distinct_tolerance=DISTINCT_TOLERANCE_MM):
    """The nominal parameters of six :class:`LinkGeometry` and the checks (module docstring).

    ``dTp`` (4, 4) is the platform frame at home in {d}. A link given as None
    is not defined yet: the others are checked as far as they can be alone
    (the checks of the whole robot, distinct carriage joints among the links
    given aside, wait for all six). Returns a :class:`RobotDefinition`; the
    parameters are None while a link is missing or any check fails at error level.
    """
    links = list(links)
    if len(links) != LINKS:
        raise ValueError(f"a robot has {LINKS} links, not {len(links)}")
    given = [i for i, g in enumerate(links) if g is not None]
    nan3 = np.full(3, np.nan)
    P = to_platform_frame(dTp, [nan3 if g is None else g.platform for g in links])
    B = to_platform_frame(dTp, [nan3 if g is None else g.carriage for g in links])
    track = to_platform_frame(dTp, np.array([[nan3, nan3] if g is None else g.track
                                             for g in links]))
    out = RobotDefinition(track_offset=np.full(LINKS, np.nan), closure=np.full(LINKS, np.nan))
    span = track[:, 1] - track[:, 0]
    span_length = np.linalg.norm(span, axis=1)
    u = np.zeros((LINKS, 3))
    stroke = np.zeros((LINKS, 2))
    l = np.zeros(LINKS)
    for i in given:
        if span_length[i] <= distinct_tolerance:
            out.problems.append(LinkProblem(i + 1, "on track", "the track's two points are "
                                            "the same point: no direction"))
            continue
        limits = None if links[i].limits is None else to_platform_frame(dTp, links[i].limits)
        u[i], (lo, hi), out.track_offset[i] = track_axis(P[i], B[i], track[i], limits,
                                                         links[i].reversed)
        if out.track_offset[i] > on_track_tolerance:
            out.problems.append(LinkProblem(
                i + 1, "on track", f"the carriage joint is {out.track_offset[i]:.4g} mm off "
                f"its track's line (tolerance {on_track_tolerance:g} mm)"))
        # Home at a track's very end (drawn so) is on the track, not beyond it.
        lo = 0.0 if 0.0 < lo <= on_track_tolerance else lo
        hi = 0.0 if -on_track_tolerance <= hi < 0.0 else hi
        if not lo <= 0.0 <= hi:
            beyond = lo if lo > 0 else -hi
            out.problems.append(LinkProblem(
                i + 1, "on track", f"the carriage joint at home is {beyond:.4g} mm beyond the "
                f"{'start' if lo > 0 else 'end'} of its track (stroke [{lo:.4g}, {hi:.4g}] mm)"))
        stroke[i] = lo, hi
        distance = float(np.linalg.norm(P[i] - B[i]))
        l[i] = distance if links[i].length is None else links[i].length
        out.closure[i] = distance - l[i]
        if not l[i] > 0:
            out.problems.append(LinkProblem(i + 1, "closure", f"the link length {l[i]:.6g} mm "
                                            f"is not positive"))
        elif abs(out.closure[i]) > closure_tolerance:
            out.problems.append(LinkProblem(
                i + 1, "closure", f"|P - B| = {distance:.6g} mm at home but the link length is "
                f"{l[i]:.6g} mm ({out.closure[i]:+.4g} mm; tolerance {closure_tolerance:g} mm)"))
    for i in given:
        for j in (j for j in given if j < i):
            if np.linalg.norm(B[i] - B[j]) <= distinct_tolerance:
                same_p = np.linalg.norm(P[i] - P[j]) <= distinct_tolerance
                what = "is the same link as" if same_p else "has the same carriage joint as"
                out.problems.append(LinkProblem(i + 1, "distinct", f"{what} link {j + 1}"))
    if out.errors or len(given) < LINKS:
        return out
    params = RobotParameters(P, B, u, l, stroke=stroke)
    out.condition, weak = home_conditioning(params)
    if not out.condition <= JACOBIAN_CONDITION_WARNING:
        severity = "warning" if out.condition <= JACOBIAN_CONDITION_ERROR else "error"
        limit = JACOBIAN_CONDITION_WARNING if severity == "warning" else JACOBIAN_CONDITION_ERROR
        others = ", ".join(str(k + 1) for k in weak)
        for k in weak:
            out.problems.append(LinkProblem(
                k + 1, "conditioning", f"the robot is near a singularity at home: condition "
                f"number {out.condition:.4g} > {limit:g}; links {others} are nearly dependent "
                f"(check their tracks and joints)", severity=severity))
    if not out.errors:
        out.params = params
    return out


def home_conditioning(params):
    """``(condition, links)``: the scaled inverse Jacobian's condition number at home and the
    0-based links of its most nearly dependent combination (inf and all links when singular)."""
    with np.errstate(divide="ignore", invalid="ignore"):  # a link square to its track
        J = kinematics.inverse_jacobian(params, np.eye(4), np.zeros(LINKS)).copy()
        J[:, 3:] /= max(kinematics.characteristic_length(params), 1e-9)
    if not np.all(np.isfinite(J)):
        return float("inf"), list(range(LINKS))
    left, s, _ = np.linalg.svd(J)
    condition = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    # Rows are links; every combination of rows as weak as JACOBIAN_CONDITION_WARNING counts (a
    # singularity of several dimensions has as many), at least the weakest one.
    weak = left[:, (s <= s[0] / JACOBIAN_CONDITION_WARNING) | (np.arange(LINKS) == LINKS - 1)]
    share = np.linalg.norm(weak, axis=1)
    return condition, [int(k) for k in np.flatnonzero(share >= WEAK_LINK_SHARE * share.max())]
