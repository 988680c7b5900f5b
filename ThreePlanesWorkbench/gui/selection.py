"""Selection helpers: a gate that admits planar faces only, and face look-up."""

import Part


def planar_face(obj, sub):
    """The face ``sub`` (e.g. ``"Face3"``) of ``obj`` when it is planar, else None.

    ``sub`` may be a sub-object path (``"Body.Pad.Face3"``) as 0.20 passes them;
    the face comes back placed in the document's global frame.
    """
    if not sub or not sub.split(".")[-1].startswith("Face"):
        return None
    try:
        face = obj.getSubObject(sub)
    except Exception:  # FreeCAD raises assorted errors for bad paths
        return None
    if not isinstance(face, Part.Face):
        return None
    return face if isinstance(face.Surface, Part.Plane) else None


class PlanarFaceGate:
    """``Gui.Selection.addSelectionGate`` filter: planar faces only.

    ``rejected`` counts refusals and ``last_refusal`` says why (shown in the panel).
    """

    def __init__(self):
        self.rejected = 0
        self.last_refusal = ""

    def allow(self, doc, obj, sub):
        if not sub:
            # Whole objects may be pre-selected by hovering the tree; they never fill a slot.
            return False
        if planar_face(obj, sub) is not None:
            return True
        self.rejected += 1
        self.last_refusal = f"{obj.Label}.{sub} is not a planar face"
        return False

