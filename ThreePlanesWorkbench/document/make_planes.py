"""Make-functions of the ``ThreePlanes::Planes`` object: the three planes picked on the CAD
model, checked (one transaction each, :mod:`.changes`).

Typical use (``freecadcmd``)::

    from ThreePlanesWorkbench.document import make_planes
    planes = make_planes.make_planes(doc, (solid, "Face6"), (solid, "Face3"), (solid, "Face9"))
"""

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import PLANE_NAMES
from ThreePlanesWorkbench.document import geometry
from ThreePlanesWorkbench.document.changes import new_object, recompute_checked, transaction
from ThreePlanesWorkbench.document.kinds import require_kind
from ThreePlanesWorkbench.document.objects import PlanesProxy


def _links(face):
    """``(obj, "Face3")`` or ``(obj, ["Face3"])`` -> ``(obj, ["Face3"])``."""
    if not isinstance(face, (tuple, list)) or len(face) != 2:
        raise InputError(f"a face is given as (object, 'FaceN'), not {face!r}")
    obj, sub = face
    subs = [sub] if isinstance(sub, str) else list(sub)
    return obj, subs


def make_planes(doc, alpha, beta, gamma, label="Planes"):
    """The three planes on the CAD model: ``(object, "FaceN")`` for alpha, beta and gamma.

    Refuses (InputError, document unchanged) a face that is not planar or not
    of a solid, the same face twice, and a degenerate triple (planes nearly
    parallel, normals nearly coplanar). Returns the ``ThreePlanes::Planes``
    object, whose ``NominalFrame`` is the platform frame the faces define.
    """
    links = [_links(f) for f in (alpha, beta, gamma)]
    with transaction(doc, "Pick the three planes"):
        obj = new_object(doc, "App::FeaturePython", PlanesProxy, "Planes", label)
        for name, link in zip(PLANE_NAMES, links):
            setattr(obj, name.capitalize(), link)
        _check_planes(obj)
        recompute_checked(doc, [obj])
    return obj


def set_planes(planes_obj, alpha=None, beta=None, gamma=None):
    """Re-pick some of the faces of a Planes object (one transaction, checked as make_planes)."""
    require_kind(planes_obj, PlanesProxy.Type)
    doc = planes_obj.Document
    with transaction(doc, "Change the three planes"):
        for name, face in zip(PLANE_NAMES, (alpha, beta, gamma)):
            if face is not None:
                setattr(planes_obj, name.capitalize(), _links(face))
        _check_planes(planes_obj)
        recompute_checked(doc, [planes_obj])
    return planes_obj


def _check_planes(obj):
    """Run the Planes checks directly (so their message reaches the caller as it is) and
    make the object depend on the containers that place its faces."""
    geometry.nominal_frame(geometry.planes_of(obj))
    containers = []
    for name in PLANE_NAMES:
        target, subs = getattr(obj, name.capitalize())
        owner, _ = geometry.resolve_element(target, subs[0])
        containers.extend(c for c in geometry.containers(owner) if c not in containers)
    obj.Containers = containers
