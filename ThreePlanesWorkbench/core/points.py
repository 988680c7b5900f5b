"""The points model every CMM reader produces (SPEC.md section 2).

A :class:`PlanePoints` holds the probe points of one plane of one pose, in the
CMM frame {m}, mm; a :class:`Measurements` holds all of them. Plane labels are
``alpha``, ``beta``, ``gamma`` once mapped (``core.plane_map``); before mapping
they are the CMM's feature labels.
"""

from dataclasses import dataclass, field

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError

PLANE_NAMES = ("alpha", "beta", "gamma")
#: Points whose RMS distance from their best-fit line is below COLLINEAR_ABSOLUTE (mm) and
#: COLLINEAR_RELATIVE x their extent lie on a line and define no plane (the readers' check,
#: formats/plane_checks.py, adds the two; the fit, engine/measure/planes.py, takes either).
COLLINEAR_ABSOLUTE = 1e-7
COLLINEAR_RELATIVE = 1e-9


@dataclass
class PlanePoints:
    """Probe points of one plane at one pose.

    Attributes
    ----------
    pose : int
        Pose number (0 and every pose at zero motor displacement is home).
    label : str
        ``alpha``/``beta``/``gamma`` or the CMM feature label.
    xyz : ndarray (n, 3)
        Points in {m}, mm: probe-compensated surface points unless
        ``compensated`` is False (then ball centres, ``probe_radius`` off the
        surface on the outward side).
    ijk : ndarray (n, 3) or None
        Outward normal / probe vector of each point, when the file gives it.
    lines : list of int or None
        Source line (or element index) of each point, for messages.
    source : str
        The file the points came from.
    fitted : tuple (point, normal) or None
        A plane the CMM already fitted (DMIS ``FA(..)=FEAT/PLANE``, QIF
        Location/Normal), used when there are no raw points.
    compensated : bool
        False when ``xyz`` are probe-ball centres (QIF ``Compensated`` false);
        the plane fit then moves the plane by ``-probe_radius`` along its
        outward normal (``engine/measure/planes.fit_plane``).
    probe_radius : float
        Probe ball radius, mm (0 when unknown or irrelevant).
    feature : str or None
        The CMM's own feature label, kept when ``label`` is mapped to a plane name.
    nominal : tuple (point, normal) or None
        The nominal plane (DMIS ``F(..)=FEAT/PLANE``, QIF FeatureNominal), for
        display and comparison; never used as a measurement.

    Readers guarantee (``formats.plane_checks.check_plane``): ``xyz`` holds
    three or more points not on a line, or is empty and ``fitted`` is set;
    ``ijk`` and the fitted normal are unit vectors.
    """

    pose: int
    label: str
    xyz: np.ndarray
    ijk: np.ndarray = None
    lines: list = None
    source: str = None
    fitted: tuple = None
    compensated: bool = True
    probe_radius: float = 0.0
    feature: str = None
    nominal: tuple = None

    def __post_init__(self):
        self.xyz = np.asarray(self.xyz, dtype=float).reshape(-1, 3)
        if self.ijk is not None:
            self.ijk = np.asarray(self.ijk, dtype=float).reshape(-1, 3)

    def relabelled(self, label, feature):
        """A copy named ``label``, keeping the CMM's label ``feature`` (the arrays shared).

        As ``dataclasses.replace`` without its checks again (a campaign maps
        thousands of planes; this one passed them when it was made).
        """
        copy = object.__new__(PlanePoints)
        copy.__dict__.update(self.__dict__, label=label, feature=feature)
        return copy

    def where(self, k=0):
        """(file, line) of point ``k`` for error messages."""
        line = self.lines[k] if self.lines and k < len(self.lines) else None
        return self.source, line


@dataclass
class OtherFeature:
    """A feature a reader met that is not a plane (a circle, a point...), kept for messages."""

    pose: int
    label: str
    kind: str
    source: str = None
    line: int = None


def feature_kind(kind):
    """``'a CIRCLE feature'`` / ``'an EdgePoint feature'``: the :attr:`OtherFeature.kind`
    of a feature of type ``kind``, as messages name it."""
    return f"{'an' if kind[:1].lower() in 'aeiou' else 'a'} {kind} feature"


@dataclass
class Measurements:
    """All probe points of a measurement campaign, grouped by (pose, label).

    ``others`` lists the features of the files that are not planes, so that a
    plane map naming one of them can say what it is; ``diagnostics`` what the
    readers found odd but not wrong (:class:`~.diagnostics.Diagnostics`).
    """

    planes: list = field(default_factory=list)
    others: list = field(default_factory=list)
    diagnostics: list = field(default_factory=list)

    def add(self, plane_points):
        self.planes.append(plane_points)

    def poses(self):
        """Sorted pose numbers."""
        return sorted({p.pose for p in self.planes})

    def by_pose(self):
        """``{pose: {label: PlanePoints}}``."""
        grouped = {}
        for p in self.planes:
            grouped.setdefault(p.pose, {})[p.label] = p
        return dict(sorted(grouped.items()))

    def require_planes(self):
        """Raise :class:`InputError` unless every pose has alpha, beta and gamma."""
        for pose, planes in self.by_pose().items():
            for name in PLANE_NAMES:
                if name not in planes:
                    sources = sorted({p.source for p in planes.values() if p.source})
                    raise InputError(f"pose {pose}: plane {name} is missing (found "
                                     f"{', '.join(sorted(planes))})",
                                     file=", ".join(sources) or None)
        return self
