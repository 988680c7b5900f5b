"""The workbench's objects told by their kind: ``"ThreePlanes::<Kind>"``, their proxy's ``Type``.

An object's kind, a check that an object is of a kind, and the objects of a kind in
a document or in a session's group.
"""

from ThreePlanesWorkbench.core.errors import InputError


def kind_of(obj):
    """``"ThreePlanes::<Kind>"`` of a workbench object, else None."""
    proxy = getattr(obj, "Proxy", None)
    type_name = getattr(proxy, "Type", None)
    return type_name if isinstance(type_name, str) and type_name.startswith(
        "ThreePlanes::") else None


def require_kind(obj, kind):
    """``obj``, or an InputError when it is not of ``kind``."""
    if kind_of(obj) != kind:
        label = getattr(obj, "Label", repr(obj))
        raise InputError(f"{label} is not a {kind} object")
    return obj


def find(doc, kind):
    """The document's objects of ``kind`` (``"ThreePlanes::Session"`` ...)."""
    return [o for o in doc.Objects if kind_of(o) == kind]


def children(session, kind):
    """The session's objects of ``kind`` (e.g. ``ThreePlanes::Measurement``), in group order."""
    return [o for o in session.Group if kind_of(o) == kind]
