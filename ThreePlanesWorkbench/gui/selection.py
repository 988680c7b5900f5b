"""Planar faces in the selection: the face a pick names, and the gate that admits only those."""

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

    ``rejected`` counts refusals and ``last_refusal`` says why; ``on_refusal(reason)``,
    when given, is called at each refusal, so that the panel says why at once. FreeCAD
    asks the gate when the pointer moves onto an element too (pre-selection, with the
    forbidden cursor) and again at the click: either way the element cannot be picked.
    """

    def __init__(self, on_refusal=None):
        self.rejected = 0
        self.last_refusal = ""
        self.on_refusal = on_refusal

    def allow(self, doc, obj, sub):
        if not sub:
            # Whole objects may be pre-selected by hovering the tree; they never fill a slot.
            return False
        if planar_face(obj, sub) is not None:
            return True
        self.rejected += 1
        self.last_refusal = f"{obj.Label}.{sub} is not a planar face"
        if self.on_refusal is not None:
            self.on_refusal(self.last_refusal)
        return False
