"""QIF 3 measurement results (ISO 23952, XML) as probe points of planes.

One file is one pose (SPEC.md section 2). What is read:

- ``Results/MeasurementResultsSet/MeasurementResults/MeasuredFeatures/
  PlaneFeatureMeasurement``: ``Location`` and ``Normal`` (the CMM's fitted plane,
  ``PlanePoints.fitted``) and the raw points it refers to, through
  ``RangePointSetId range="first last"`` (1-based, inclusive; no range = the
  whole set) or ``MeasuredPointSetId``, in ``MeasuredPointSet`` elements
  (``Points`` x y z triples, optional ``Normals``, ``Compensated``,
  ``ProbeRadius``);
- the feature's name: ``FeatureItemId`` -> ``FeatureItem/FeatureName``, else its
  ``FeatureNominal``'s ``Name``, else ``id<measurement id>``; the nominal's
  Location/Normal become ``PlanePoints.nominal``; a plane's ``FeatureItemId``
  that names no element is an error (its name unknown, no plane map could
  name it, and its pose would lose a plane unseen);
- ``FileUnits/PrimaryUnits/LinearUnit`` (``UnitConversion/Factor`` to metres,
  or the unit name; mm when absent).

Uncompensated points (``Compensated`` false) are probe-ball centres: they are
kept as they are with ``compensated=False`` and ``probe_radius`` set, and the
plane fit (``engine/measure/planes.fit_plane``) moves the plane one radius inward.

The XML is parsed by ``formats.xml_tree`` (expat, which never fetches
external entities; a DOCTYPE or ENTITY declaration is refused outright, no
entity expansion at all). QIF 2 files (another namespace and element names) are
not supported and say so.
"""

import numpy as np

from ThreePlanesWorkbench.core.diagnostics import gathering
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.formats.plane_checks import check_plane, silent_planes
from ThreePlanesWorkbench.core.points import (Measurements, OtherFeature, PlanePoints,
                                               feature_kind)
from ThreePlanesWorkbench.formats.file_names import pose_from_name
from ThreePlanesWorkbench.formats.length_units import LENGTH_UNITS
from ThreePlanesWorkbench.formats.numbers import parse_number
from ThreePlanesWorkbench.formats.xml_tree import parse_xml

QIF3_NAMESPACE = "http://qifstandards.org/xsd/qif3"
_MEASUREMENT = "FeatureMeasurement"
#: Unit names of ``LinearUnit/UnitName`` without a conversion factor -> mm.
QIF_UNITS = dict(LENGTH_UNITS, m=1000.0, meter=1000.0, metre=1000.0, cm=10.0,
                 micrometer=1e-3, um=1e-3, ft=304.8, foot=304.8, feet=304.8)


def read_qif(path, units=None, pose=None, diagnostics=None):
    """Read the planes of one QIF 3 results file (one pose) into :class:`Measurements`.

    ``units`` (mm or inch) applies when the file has no FileUnits (FileUnits
    that contradict it are an error); ``pose`` overrides the pose number of
    the file name. Raises :class:`InputError` naming the file, line and element.
    """
    diagnostics = gathering(diagnostics)
    tree = parse_xml(path)
    root = tree.root
    _check_version(tree, path)
    scale = _file_units(tree, path, units)
    by_id = {}
    for element in root.iter():
        if "id" in element.attrib:
            by_id.setdefault(element.attrib["id"].strip(), element)
    out = Measurements(diagnostics=diagnostics)
    planes, results_with_planes = [], set()
    for results in root.iter("MeasurementResults"):
        for features in results.findall("MeasuredFeatures"):
            for meas in features:
                if not meas.tag.endswith(_MEASUREMENT):
                    continue
                name = _feature_name(meas, by_id)
                kind = meas.tag[:-len(_MEASUREMENT)]
                line, _ = tree.where(meas)
                if kind != "Plane":
                    out.others.append(OtherFeature(None, name, feature_kind(kind), path, line))
                    continue
                item_id = (meas.findtext("FeatureItemId") or "").strip()
                if item_id and item_id not in by_id:
                    # its name unknown, no plane map could name it: it would vanish
                    raise InputError(f"the FeatureItemId {item_id!r} of "
                                     f"PlaneFeatureMeasurement {meas.attrib.get('id', '?')} "
                                     f"names no element of the file (which plane is it?)",
                                     file=path, line=line, element=tree.where(meas)[1])
                planes.append(_plane(tree, meas, name, by_id, scale, path))
                results_with_planes.add(results)
    if len(results_with_planes) > 1:
        raise InputError(f"{len(results_with_planes)} MeasurementResults hold planes: a QIF "
                         "file is one pose (split it, one file per pose)", file=path)
    if not planes:
        found = ", ".join(f"{o.label} ({o.kind})" for o in out.others) or "no features"
        raise InputError(f"no PlaneFeatureMeasurement in the file (found: {found})",
                         file=path)
    file_pose = pose_from_name(path, pose)
    seen = {}
    clean = silent_planes([plane for plane, _, _ in planes])  # at once; the others in turn
    for k, (plane, element, fitted_line) in enumerate(planes):
        if plane.label.lower() in seen:
            raise InputError(f"two planes are named {plane.label!r} (the other at line "
                             f"{seen[plane.label.lower()]})", file=path,
                             line=tree.where(element)[0], element=tree.where(element)[1])
        seen[plane.label.lower()] = tree.where(element)[0]
        plane.pose = file_pose
        if k in clean:
            plane.ijk = clean[k]
        else:
            check_plane(plane, element=tree.where(element)[1], fitted_line=fitted_line,
                        diagnostics=diagnostics)
        out.add(plane)
    for other in out.others:
        other.pose = file_pose
    return out


def _check_version(tree, path):
    root, namespace = tree.root, tree.namespace
    version = root.attrib.get("versionQIF", "").strip()
    qif2 = "qif2" in namespace.lower() or version.startswith("2") or any(
        e.tag == "FeatureActuals" or e.tag.endswith("FeatureActual") for e in root.iter())
    if qif2:
        raise InputError("a QIF 2 file (namespace "
                         f"{namespace or 'none'}, versionQIF {version or 'absent'}): QIF 2 "
                         "is not supported; export QIF 3 results", file=path, line=1,
                         element=root.tag)
    if root.tag != "QIFDocument":
        raise InputError(f"not a QIF document (the root element is <{root.tag}>)", file=path,
                         line=1, element=root.tag)
    if namespace and namespace != QIF3_NAMESPACE:
        raise InputError(f"unknown QIF namespace {namespace!r} (expected {QIF3_NAMESPACE})",
                         file=path, line=1, element=root.tag)


def _file_units(tree, path, units):
    """Scale to mm of the file's linear unit (the user's ``units`` when absent)."""
    unit = tree.root.find("FileUnits/PrimaryUnits/LinearUnit")
    user = None
    if units:
        key = units.strip().lower()
        if key not in LENGTH_UNITS:
            raise InputError(f"unknown unit {units!r} (known: mm, inch)",
                             element="units option")
        user = LENGTH_UNITS[key]
    if unit is None:
        return 1.0 if user is None else user
    line, where = tree.where(unit)
    factor = unit.find("UnitConversion/Factor")
    name = (unit.findtext("UnitName") or "").strip()
    if factor is not None:
        scale = 1000.0 * parse_number(factor.text or "", "the unit conversion factor", path,
                                      *tree.where(factor))
        if scale <= 0:
            raise InputError(f"unit conversion factor {factor.text.strip()!r} is not positive",
                             file=path, line=tree.where(factor)[0],
                             element=tree.where(factor)[1])
    elif name.lower() in QIF_UNITS:
        scale = QIF_UNITS[name.lower()]
    else:
        raise InputError(f"unknown unit {name!r} (and no UnitConversion)", file=path,
                         line=line, element=where)
    if user is not None and not np.isclose(scale, user):
        raise InputError(f"the file's unit is {name or 'not mm'} but the units option says "
                         f"{units}", file=path, line=line, element=where)
    return scale


def _item_and_nominal(meas, by_id):
    """The FeatureItem and FeatureNominal elements of a measurement (or None)."""
    item = by_id.get((meas.findtext("FeatureItemId") or "").strip())
    if item is None:
        return None, None
    return item, by_id.get((item.findtext("FeatureNominalId") or "").strip())


def _feature_name(meas, by_id):
    item, nominal = _item_and_nominal(meas, by_id)
    if item is not None:
        name = (item.findtext("FeatureName") or "").strip()
        if name:
            return name
        for source in (nominal, item):
            if source is not None and (source.findtext("Name") or "").strip():
                return source.findtext("Name").strip()
    return f"id{meas.attrib.get('id', '?').strip()}"


def _nominal_plane(tree, meas, by_id, scale, path):
    """``(point, normal)`` of the plane's FeatureNominal, or None."""
    _, nominal = _item_and_nominal(meas, by_id)
    if nominal is None or nominal.find("Location") is None or nominal.find("Normal") is None:
        return None
    return (_vector(tree, nominal.find("Location"), "Location", path, scale),
            _vector(tree, nominal.find("Normal"), "Normal", path))


def _vector(tree, element, what, path, scale=1.0):
    line, where = tree.where(element)
    tokens = (element.text or "").split()
    if len(tokens) != 3:
        raise InputError(f"{what} has {len(tokens)} numbers, expected 3", file=path,
                         line=line, element=where)
    return np.array([parse_number(t, what, path, line, where) for t in tokens]) * scale


def _plane(tree, meas, name, by_id, scale, path):
    """``(PlanePoints, element, fitted_line)`` of a PlaneFeatureMeasurement."""
    location, normal = meas.find("Location"), meas.find("Normal")
    fitted, fitted_line = None, None
    if location is not None and normal is not None:
        fitted = (_vector(tree, location, "Location", path, scale),
                  _vector(tree, normal, "Normal", path))
        fitted_line = tree.where(normal)[0]
    elif (location is None) != (normal is None):
        present = location if location is not None else normal
        line, where = tree.where(present)
        raise InputError(f"plane {name} has a {present.tag} but no "
                         f"{'Normal' if normal is None else 'Location'}", file=path,
                         line=line, element=where)
    chunks = [_referenced_points(tree, ref, by_id, scale, path) for ref in meas.iter()
              if ref.tag in ("RangePointSetId", "MeasuredPointSetId", "PointSetId")]
    lines, xyz, ijk, compensation = [], [], [], set()
    for chunk_lines, chunk_xyz, chunk_ijk, compensated, radius in chunks:
        lines += chunk_lines
        xyz.append(chunk_xyz)
        ijk.append(chunk_ijk)
        compensation.add((compensated, radius))
    if len(compensation) > 1:
        line, where = tree.where(meas)
        raise InputError(f"plane {name} mixes point sets of different probe compensation or "
                         "radius", file=path, line=line, element=where)
    compensated, radius = compensation.pop() if compensation else (True, 0.0)
    with_ijk = bool(chunks) and all(v is not None for v in ijk)
    plane = PlanePoints(pose=0, label=name,
                        xyz=np.concatenate(xyz) if xyz else np.zeros((0, 3)),
                        ijk=np.concatenate(ijk) if with_ijk else None,
                        lines=lines, source=path, fitted=fitted,
                        nominal=_nominal_plane(tree, meas, by_id, scale, path),
                        compensated=compensated, probe_radius=radius)
    return plane, meas, fitted_line


def _referenced_points(tree, ref, by_id, scale, path):
    """``(lines, xyz, ijk|None, compensated, probe_radius)`` of one point-set reference."""
    line, where = tree.where(ref)
    set_id = (ref.text or "").strip()
    point_set = by_id.get(set_id)
    if point_set is None or point_set.tag != "MeasuredPointSet":
        raise InputError(f"{ref.tag} {set_id!r} names no MeasuredPointSet", file=path,
                         line=line, element=where)
    xyz, ijk, compensated, radius = _point_set(tree, point_set, scale, path)
    first, last = 1, len(xyz)
    if "range" in ref.attrib:
        bounds = ref.attrib["range"].split()
        if len(bounds) != 2 or not all(b.isdigit() for b in bounds):
            raise InputError(f"range {ref.attrib['range']!r} is not 'first last' (1-based)",
                             file=path, line=line, element=where)
        first, last = int(bounds[0]), int(bounds[1])
        if not 1 <= first <= last <= len(xyz):
            raise InputError(f"range {first} {last} is outside the {len(xyz)} points of "
                             f"MeasuredPointSet {set_id}", file=path, line=line, element=where)
    point_line = tree.where(point_set.find("Points"))[0]
    return ([point_line] * (last - first + 1), xyz[first - 1:last],
            None if ijk is None else ijk[first - 1:last], compensated, radius)


def _point_set(tree, point_set, scale, path):
    """``(xyz (n, 3) mm, ijk (n, 3) or None, compensated, probe_radius mm)`` of a set."""
    line, where = tree.where(point_set)
    points = point_set.find("Points")
    if points is None:
        raise InputError("MeasuredPointSet without Points", file=path, line=line,
                         element=where)
    xyz = _triples(tree, points, "Points", path) * scale
    count = point_set.attrib.get("count", points.attrib.get("count"))
    if count is not None and (not count.strip().isdigit() or int(count) != len(xyz)):
        raise InputError(f"count={count!r} but Points holds {len(xyz)} points", file=path,
                         line=line, element=where)
    normals = point_set.find("Normals")
    ijk = None
    if normals is not None:
        ijk = _triples(tree, normals, "Normals", path)
        if len(ijk) != len(xyz):
            raise InputError(f"{len(ijk)} Normals for {len(xyz)} Points", file=path,
                             line=tree.where(normals)[0], element=tree.where(normals)[1])
    flag = point_set.find("Compensated")
    compensated = True
    if flag is not None:
        text = (flag.text or "").strip().lower()
        if text not in ("true", "false", "1", "0"):
            raise InputError(f"Compensated {flag.text!r} is not true or false", file=path,
                             line=tree.where(flag)[0], element=tree.where(flag)[1])
        compensated = text in ("true", "1")
    radius_element = point_set.find("ProbeRadius")
    radius = 0.0
    if radius_element is not None:
        radius = parse_number(radius_element.text or "", "ProbeRadius", path,
                              *tree.where(radius_element)) * scale
        if radius < 0:
            raise InputError("ProbeRadius is negative", file=path,
                             line=tree.where(radius_element)[0],
                             element=tree.where(radius_element)[1])
    if not compensated and radius_element is None:
        raise InputError("uncompensated points (ball centres) but no ProbeRadius", file=path,
                         line=line, element=where)
    return xyz, ijk, compensated, radius


def _triples(tree, element, what, path):
    line, where = tree.where(element)
    tokens = (element.text or "").split()
    if not tokens or len(tokens) % 3:
        raise InputError(f"{what} holds {len(tokens)} numbers, not x y z triples", file=path,
                         line=line, element=where)
    values = [parse_number(t, f"a number of {what}", path, line, where) for t in tokens]
    return np.array(values, dtype=float).reshape(-1, 3)
