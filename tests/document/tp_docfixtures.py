"""Shared set-up of the document tests (not a test module: its name is outside tp_doc_*)."""
import FreeCAD
import numpy as np

from ThreePlanesWorkbench.document import demo_model, make_planes
from ThreePlanesWorkbench.engine.simulate.twin import make_twin


def new_document(test, name):
    """A fresh document closed when ``test`` ends."""
    doc = FreeCAD.newDocument(name)
    internal = doc.Name
    test.addCleanup(lambda: FreeCAD.closeDocument(internal)
                    if internal in FreeCAD.listDocuments() else None)
    return doc


def robot_with_planes(doc, params=None, dTb=None):
    """The default robot drawn in ``doc`` and its Planes object: ``(built, planes)``."""
    twin = make_twin(seed=3)
    params = twin.nominal if params is None else params
    built = demo_model.build_robot(doc, params, dTb=twin.mTb if dTb is None else dTb)
    ee, faces = built["end_effector"], built["faces"]
    planes = make_planes.make_planes(doc, *[(ee, faces[n]) for n in ("alpha", "beta", "gamma")])
    return built, planes


def snapshot(doc):
    """What a refused command must leave unchanged: the objects and their labels."""
    return sorted((o.Name, o.Label) for o in doc.Objects)


def placement_matrix(placement):
    return np.array(placement.toMatrix().A).reshape(4, 4)
