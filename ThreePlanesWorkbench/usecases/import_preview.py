"""What an import of probe points would make, checked before it is made: the CMM's labels
mapped to alpha, beta and gamma, the planes fitted, the frames found, the motor
displacements paired with the poses, and whether the naming fits the CAD model's faces.

The Import panel previews with these (``gui/panel_import.py``); the document is changed
only when its OK imports what they accepted.
"""

import numpy as np

from ThreePlanesWorkbench.core.plane_map import map_planes
from ThreePlanesWorkbench.core.points import PLANE_NAMES
from ThreePlanesWorkbench.engine.calibrate.pose_pairing import motors_table, pair_poses
from ThreePlanesWorkbench.engine.measure.campaign_frames import frames_from_fits
from ThreePlanesWorkbench.engine.measure.campaign_planes import measured_planes
from ThreePlanesWorkbench.engine.measure.plane_labels import naming_check, naming_text
from ThreePlanesWorkbench.engine.measure.poses import home_poses


def check_import(raw, mapping, motors, motors_source, diagnostics):
    """``(mapped Measurements, fits)`` of the points ``raw`` read with ``mapping``
    ``{cmm_label: plane}``: each pose's planes fitted and its frame found, and the motor
    displacements ``motors`` ``(poses, h (N, 6) mm)`` (None: none) paired with the poses
    as the import will pair them (``motors_source``: their file, for the messages).

    InputError for what would refuse the import; what is odd goes to ``diagnostics``.
    """
    mapped = map_planes(raw, mapping).require_planes()
    fits = measured_planes(mapped, diagnostics=diagnostics)
    frames_from_fits(fits, mapped, diagnostics=diagnostics)
    if motors is not None:
        pair_poses(mapped, motors, motors_source, diagnostics=diagnostics)
    return mapped, fits


def naming_problem(fits, cad_normals, motors, labels, faces_label):
    """Why the label mapping looks wrong against the CAD model's faces ("" when it fits).

    ``fits``: ``{pose: {plane: fit}}`` as :func:`check_import` gives; ``cad_normals``
    ``{plane: outward normal (3,)}`` of the faces picked on the model (any frame; a
    normal not finite or of no length checks nothing: ""); ``motors`` as
    :func:`check_import` takes; ``labels``
    ``{plane: cmm_label}``; ``faces_label``: the picked faces' object, for the message.
    At home the measured normals are the faces' turned by one rotation
    (``engine.measure.plane_labels``): the first home pose is compared, else the first.
    """
    if not all(np.isfinite(v).all() and np.linalg.norm(v) > 0.5 for v in cad_normals.values()):
        return ""
    poses = list(fits)
    table = None if motors is None else motors_table(motors)
    homes = [p for p, home in zip(poses, home_poses(poses, table)) if home]
    home = homes[0] if homes else poses[0]
    wrong = naming_check({n: fits[home][n].normal for n in PLANE_NAMES}, cad_normals)
    if wrong is None:
        return ""
    renaming, given, best = wrong
    fix = ", ".join(f"{labels[m]} is {renaming[m]}" for m in PLANE_NAMES if renaming[m] != m)
    return (f"Not importable: {naming_text(renaming)} against the faces picked in "
            f"{faces_label} (at pose {home} the named planes are {given:.0f} deg off "
            f"their faces, {best:.2g} deg once renamed). Map the CMM's labels so that "
            f"{fix}.")
