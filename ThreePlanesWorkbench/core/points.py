"""The points model every CMM reader produces (SPEC.md section 2).

A :class:`PlanePoints` holds the probe points of one plane of one pose, in the
CMM frame {m}, mm; a :class:`Measurements` holds all of them. Plane labels are
``alpha``, ``beta``, ``gamma`` once mapped; before mapping they are the CMM's
feature labels.
"""

from dataclasses import dataclass, field

import numpy as np

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.diagnostics import Diagnostic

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

    def mapped(self, plane_map=None, skip_unmapped=False):
        """Measurements with labels mapped to alpha/beta/gamma.

        ``plane_map`` is ``{cmm_label: plane_name}`` (see :func:`parse_plane_map`);
        labels are compared case-insensitively. Without a map, labels that
        already are plane names are normalised to lower case. With a map, a
        plane feature it does not name (and whose label is no plane name) is an
        :class:`InputError` naming its file and line, so that no pose or plane
        vanishes unseen; with ``skip_unmapped`` such features are left out, each
        file's named in one diagnostic. The CMM label stays in
        ``PlanePoints.feature``. Also raises :class:`InputError` for a label of the
        map that matches no plane, and for two features of one pose that map to
        the same plane.
        """
        lookup = {k.lower(): v for k, v in (plane_map or {}).items()}
        out = Measurements(others=list(self.others), diagnostics=self.diagnostics)
        taken = {}
        unmapped = []
        for p in self.planes:
            key = p.label.lower()
            name = lookup.get(key, key if key in PLANE_NAMES else None)
            if name is None:
                if not plane_map:
                    out.add(p)
                else:  # a feature the map does not name (a datum? a mislabelled file?)
                    unmapped.append(p)
                continue
            first = taken.setdefault((p.pose, name), p)
            if first is not p:
                raise InputError(f"pose {p.pose}: both {first.label!r} ({first.source}) and "
                                 f"{p.label!r} are plane {name}", file=p.source,
                                 line=p.where(0)[1])
            out.add(p.relabelled(name, p.feature or p.label))
        for label, name in (plane_map or {}).items():
            if any(q.label.lower() == label.lower() for q in self.planes):
                continue
            sources = ", ".join(sorted({q.source for q in self.planes if q.source})) or None
            kinds = sorted({o.kind for o in self.others if o.label.lower() == label.lower()})
            if kinds:
                raise InputError(f"plane label {label!r} (mapped to {name}) names "
                                 f"{' and '.join(kinds)}, not a measured plane", file=sources)
            known = sorted({q.label for q in self.planes}, key=str.lower)
            raise InputError(f"plane label {label!r} (mapped to {name}) matches no plane "
                             f"(planes read: {', '.join(known) or 'none'})", file=sources)
        if unmapped:
            self._unmapped(unmapped, out, plane_map, skip_unmapped)
        return out

    def _unmapped(self, unmapped, out, plane_map, skip):
        """Refuse (or, ``skip``, tell of) the plane features ``unmapped`` no label of
        ``plane_map`` names; a file none of whose planes is mapped loses a pose."""
        mapped_sources = {p.source for p in out.planes}
        by_file = {}
        for p in unmapped:
            by_file.setdefault(p.source, []).append(p)
        labels = ", ".join(plane_map)
        if not skip:
            source, features = next(iter(by_file.items()))
            first = features[0]
            whole = ("none of its planes is mapped, so pose "
                     f"{first.pose} would be lost" if source not in mapped_sources else
                     f"pose {first.pose}")
            names = ", ".join(sorted({q.label for q in features}, key=str.lower))
            more = (f" (and {len(by_file) - 1} other file{'s' if len(by_file) > 2 else ''})"
                    if len(by_file) > 1 else "")
            raise InputError(f"plane feature{'s' if len(features) > 1 else ''} {names} "
                             f"map{'' if len(features) > 1 else 's'} to no plane ({whole}; "
                             f"the plane map names {labels}){more}: map "
                             f"{'them' if len(features) > 1 else 'it'}, or skip unmapped "
                             f"features", file=source, line=first.where(0)[1])
        report = getattr(self.diagnostics, "warn", None)
        for source, features in by_file.items():
            names = ", ".join(f"{q.label} (pose {q.pose})" for q in features)
            text = (f"left out {len(features)} plane feature{'s' if len(features) > 1 else ''} "
                    f"the plane map does not name: {names}"
                    + ("; no plane of this file is used" if source not in mapped_sources
                       else ""))
            line = features[0].where(0)[1]
            if report is not None:
                report(text, file=source, line=line)
            else:  # a plain list (Measurements built by hand)
                self.diagnostics.append(Diagnostic(text, file=source, line=line))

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
        if label.lower() in (k.lower() for k in mapping):
            raise InputError(f"--planes: label {label!r} is mapped twice")
        if name.lower() in mapping.values():
            raise InputError(f"--planes: {name.lower()} is given twice")
        mapping[label] = name.lower()
    return mapping
