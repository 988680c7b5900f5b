"""numpy arrays as FreeCAD's vectors and placements, and placements back as (4, 4) transforms.

Lengths stay in mm; a transform is a rigid (4, 4) homogeneous matrix in the
frames its caller names (e.g. dTp: the platform frame in the document frame).
"""

import FreeCAD
import numpy as np


def vector(values):
    """FreeCAD Vector of three numbers (a point in mm, or a direction)."""
    return FreeCAD.Vector(*(float(v) for v in values))


def placement_from_matrix(T):
    """FreeCAD Placement of a rigid (4, 4) numpy transform."""
    T = np.asarray(T, dtype=float)
    return FreeCAD.Placement(FreeCAD.Matrix(*T.ravel().tolist()))


def matrix_from_placement(placement):
    """(4, 4) numpy transform of a FreeCAD Placement."""
    return np.array(placement.toMatrix().A, dtype=float).reshape(4, 4)
