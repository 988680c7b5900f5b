"""ThreePlanes Workbench: CMM-based kinematic calibration of a six-track parallel robot.

Layers, lowest first; each imports only the layers below it (README, "How the
code is laid out"; ``tests/engine/test_import_layers.py`` checks it):

- ``core``      what every layer shares: probe points and planes with their file and
                line, tables of poses, the plane map, diagnostics, errors, units and
                the link count (numpy only)
- ``formats``   readers and writers of the SPEC's files and of CMM formats (numpy only)
- ``engine``    the calibration in stages: measure (planes, frames, poses) <
                robot (parameters, kinematics) < {simulate, identify, verify}
                < plan < calibrate (numpy/scipy only; it opens no file)
- ``motion``    controller drivers and dialects, simulator, measurement sessions
                (pyserial, numpy)
- ``report``    plots and HTML reports (matplotlib)
- ``usecases``  the jobs the interfaces share, and the files of the engine's types
- ``document``  FreeCAD document objects (FreeCAD, no GUI)
- ``gui``       FreeCAD GUI: commands, task panels, overlays (FreeCADGui, Qt, Coin)
- ``cli``       ``python3 -m ThreePlanesWorkbench COMMAND``

Units: millimetres and degrees in every file and in every pose vector
``(x, y, z, phi, theta, psi)``; radians only in rotation vectors and angles
inside the engine, where a function's docstring says so.

Frames (SPEC.md section 1): the CMM's {m}, where probe points are measured; the
platform's {p}, which the three planes alpha, beta, gamma define; the base {b},
the platform frame at home (every motor at h = 0); and, in the FreeCAD layers,
the document's global frame {d}, where CAD shapes are read. A pose is bTp, the
platform in the base frame, ``bTp(k) = inverse(mTp(home)) . mTp(k)``; its pose
vector holds its translation (x, y, z) and the angles of its rotation
``R = Rz(phi) . Ry(theta) . Rx(psi)``.
"""

import os

__version__ = "0.1.0"

#: Folder of the package; resources sit beside it in the checkout.
PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))
#: Root of the checkout (holds ``resources/``).
ROOT_DIR = os.path.dirname(PACKAGE_DIR)
RESOURCES_DIR = os.path.join(ROOT_DIR, "resources")


def resource_path(*parts):
    """Absolute path of a file under ``resources/`` (icons, .ui files)."""
    return os.path.join(RESOURCES_DIR, *parts)
