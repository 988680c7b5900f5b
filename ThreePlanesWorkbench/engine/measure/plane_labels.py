"""Whether the CMM's planes were given the right names: the measured normals against the
CAD faces picked for alpha, beta and gamma.

At home the platform sits where the CAD model draws it, so its three measured outward
normals are the picked faces' normals turned by one rotation (the CMM's frame against the
model's). Under a wrong naming (alpha and beta swapped, say) no rotation maps them: a swap
reverses the corner's handedness, and a cyclic renaming moves each normal onto another
face's. :func:`naming_check` finds the naming under which one rotation fits best.
"""

import itertools

import numpy as np

from ThreePlanesWorkbench.core.points import PLANE_NAMES

#: A naming is called wrong when the one given leaves a normal this far (degrees) from its
#: face after the best rotation, while another naming fits within a third of that: far
#: above a CMM's angular noise and a machined part's deviation from its model, far below
#: the tens of degrees a wrong naming leaves on a corner of distinct faces.
WRONG_NAMING_DEG = 3.0


def _rotation_misfit(measured, cad):
    """The largest angle (degrees) between ``cad`` rows and ``measured`` rows turned by the
    rotation that fits them best (Kabsch, a proper rotation)."""
    u, _, vt = np.linalg.svd(cad.T @ measured)
    d = np.sign(np.linalg.det(u @ vt))
    rotation = u @ np.diag([1.0, 1.0, d]) @ vt
    turned = measured @ rotation.T
    cosine = np.clip(np.sum(turned * cad, axis=1), -1.0, 1.0)
    return float(np.degrees(np.arccos(cosine)).max())


def naming_check(measured, cad):
    """``None`` when the naming fits, else ``(renaming, misfit_given, misfit_best)``.

    ``measured`` and ``cad`` are ``{plane name: outward unit normal (3,)}`` for alpha,
    beta and gamma, in any two frames (the CMM's at home; the model's). ``renaming`` maps
    each measured name to the face it fits (``{"alpha": "beta", "beta": "alpha",
    "gamma": "gamma"}``); misfits are the largest normal angles in degrees.
    """
    cad_rows = np.array([cad[n] for n in PLANE_NAMES], dtype=float)
    misfits = {}
    for order in itertools.permutations(PLANE_NAMES):
        rows = np.array([measured[n] for n in order], dtype=float)
        misfits[order] = _rotation_misfit(rows, cad_rows)
    given = misfits[PLANE_NAMES]
    best = min(misfits, key=misfits.get)
    if given < WRONG_NAMING_DEG or misfits[best] > given / 3.0:
        return None
    # order[i] is the measured plane that lies on face PLANE_NAMES[i]
    return {m: face for m, face in zip(best, PLANE_NAMES)}, given, misfits[best]


def naming_text(renaming):
    """The wrong naming in words: ``"alpha and beta look swapped"``, or each move."""
    moved = [(m, renaming[m]) for m in PLANE_NAMES if renaming[m] != m]
    if len(moved) == 2:
        return f"{moved[0][0]} and {moved[0][1]} look swapped"
    return "; ".join(f"the points named {m} lie on the {f} face" for m, f in moved)
