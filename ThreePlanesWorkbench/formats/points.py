"""The points model every CMM reader produces (SPEC.md section 2).

A :class:`PlanePoints` holds the probe points of one plane of one pose, in the
CMM frame {m}, mm; a :class:`Measurements` holds all of them. Plane labels are
``alpha``, ``beta``, ``gamma`` once mapped; before mapping they are the CMM's
feature labels.
"""

from dataclasses import dataclass, field

import numpy as np

from ThreePlanesWorkbench.errors import InputError

PLANE_NAMES = ("alpha", "beta", "gamma")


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

    def __post_init__(self):
        self.xyz = np.asarray(self.xyz, dtype=float).reshape(-1, 3)
        if self.ijk is not None:
            self.ijk = np.asarray(self.ijk, dtype=float).reshape(-1, 3)

    def where(self, k=0):
        """(file, line) of point ``k`` for error messages."""
        line = self.lines[k] if self.lines and k < len(self.lines) else None
        return self.source, line


@dataclass
class Measurements:
    """All probe points of a measurement campaign, grouped by (pose, label)."""

    planes: list = field(default_factory=list)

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

    def mapped(self, plane_map=None):
        """Measurements with labels mapped to alpha/beta/gamma.

        ``plane_map`` is ``{cmm_label: plane_name}`` (see :func:`parse_plane_map`);
        labels are compared case-insensitively. Without a map, labels that
        already are plane names are normalised to lower case. Raises
        :class:`InputError` for a label of the map that matches no points of a
        pose, and for a pose that lacks one of the three planes.
        """
        lookup = {k.lower(): v for k, v in (plane_map or {}).items()}
        out = Measurements()
        for p in self.planes:
            key = p.label.lower()
            name = lookup.get(key, key if key in PLANE_NAMES else None)
            if name is None:
                if plane_map:
                    continue  # a feature the user did not map (e.g. a datum) is ignored
                out.add(p)
                continue
            out.add(PlanePoints(p.pose, name, p.xyz, p.ijk, p.lines, p.source, p.fitted,
                                p.compensated, p.probe_radius))
        if plane_map:
            for label, name in plane_map.items():
                if not any(q.label.lower() == label.lower() for q in self.planes):
                    sources = sorted({q.source for q in self.planes if q.source})
                    raise InputError(f"plane label {label!r} (mapped to {name}) matches no "
                                     f"feature", file=", ".join(sources) or None)
        return out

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


def parse_plane_map(text):
    """``"alpha=PLN_A,beta=PLN_B,gamma=PLN_C"`` -> ``{"PLN_A": "alpha", ...}``."""
    if not text:
        return None
    mapping = {}
    for part in text.split(","):
        if "=" not in part:
            raise InputError(f"--planes: {part.strip()!r} is not NAME=LABEL "
                             f"(expected alpha=LABEL,beta=LABEL,gamma=LABEL)")
        name, label = (s.strip() for s in part.split("=", 1))
        if name.lower() not in PLANE_NAMES:
            raise InputError(f"--planes: {name!r} is not alpha, beta or gamma")
        if not label:
            raise InputError(f"--planes: no label given for {name}")
        if label in mapping:
            raise InputError(f"--planes: label {label!r} is mapped twice")
        mapping[label] = name.lower()
    return mapping
