"""The plane map: which CMM feature labels are the planes alpha, beta and gamma.

The user names it as ``alpha=PLN_A,beta=PLN_B,gamma=PLN_C``
(:func:`parse_plane_map`); :func:`map_planes` applies it to what the readers
read, refusing what would lose a pose or a plane unseen.
"""

from ThreePlanesWorkbench.core.diagnostics import Diagnostic
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import PLANE_NAMES, Measurements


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


def map_planes(measurements, plane_map=None, skip_unmapped=False):
    """The :class:`Measurements` ``measurements`` with labels mapped to alpha/beta/gamma.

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
    out = Measurements(others=list(measurements.others), diagnostics=measurements.diagnostics)
    taken = {}
    unmapped = []
    for p in measurements.planes:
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
        if any(q.label.lower() == label.lower() for q in measurements.planes):
            continue
        sources = ", ".join(sorted({q.source for q in measurements.planes if q.source})) or None
        kinds = sorted({o.kind for o in measurements.others if o.label.lower() == label.lower()})
        if kinds:
            raise InputError(f"plane label {label!r} (mapped to {name}) names "
                             f"{' and '.join(kinds)}, not a measured plane", file=sources)
        known = sorted({q.label for q in measurements.planes}, key=str.lower)
        raise InputError(f"plane label {label!r} (mapped to {name}) matches no plane "
                         f"(planes read: {', '.join(known) or 'none'})", file=sources)
    if unmapped:
        _unmapped(measurements, unmapped, out, plane_map, skip_unmapped)
    return out


def _unmapped(measurements, unmapped, out, plane_map, skip):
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
    report = getattr(measurements.diagnostics, "warn", None)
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
            measurements.diagnostics.append(Diagnostic(text, file=source, line=line))
