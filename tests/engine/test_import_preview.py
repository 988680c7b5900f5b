"""An import checked before it is made (usecases/import_preview.py): labels mapped, planes
and frames found, motors paired, and a naming that does not fit the model's faces."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import Measurements, PLANE_NAMES
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.usecases.import_preview import check_import, naming_problem

#: the CMM's own feature names of alpha, beta and gamma in this campaign
CMM_LABELS = {"alpha": "PLN_A", "beta": "PLN_B", "gamma": "PLN_C"}


@pytest.fixture(scope="module")
def campaign():
    """A twin's home and 4 poses with the planes under CMM labels, and the motors."""
    twin = make_twin(seed=4)
    h = twin.calibration_motors(4)
    measured = twin.measure(h)
    raw = Measurements()
    for plane in measured.planes:
        raw.add(plane.relabelled(CMM_LABELS[plane.label], None))
    return raw, (np.arange(len(h)), h)


def test_the_preview_maps_fits_and_pairs_every_pose(campaign):
    raw, motors = campaign
    mapping = {label: name for name, label in CMM_LABELS.items()}
    mapped, fits = check_import(raw, mapping, motors, "motors.csv", Diagnostics())
    assert sorted(fits) == [0, 1, 2, 3, 4]
    assert {p.label for p in mapped.planes} == set(PLANE_NAMES)
    for pose, planes in fits.items():
        assert set(planes) == set(PLANE_NAMES)
        assert all(abs(np.linalg.norm(fit.normal) - 1) < 1e-12 for fit in planes.values())


def test_a_label_left_unmapped_and_motors_of_other_poses_are_refused(campaign):
    raw, (poses, h) = campaign
    with pytest.raises(InputError):
        check_import(raw, {"PLN_A": "alpha", "PLN_B": "beta"}, None, None, Diagnostics())
    mapping = {label: name for name, label in CMM_LABELS.items()}
    with pytest.raises(InputError):  # pose 0 to 3 measured with the motors of 10 to 14
        check_import(raw, mapping, (poses + 10, h), "motors.csv", Diagnostics())


def test_a_naming_that_does_not_fit_the_faces_says_how_to_map_the_labels(campaign):
    raw, motors = campaign
    mapping = {label: name for name, label in CMM_LABELS.items()}
    _, fits = check_import(raw, mapping, motors, None, Diagnostics())
    # The model's faces: the measured home normals seen from another frame (any rotation).
    turn = Rotation.from_rotvec([0.3, -1.1, 0.7])
    faces = {n: turn.apply(fits[0][n].normal) for n in PLANE_NAMES}
    assert naming_problem(fits, faces, motors, CMM_LABELS, "Planes") == ""
    swapped = dict(faces, alpha=faces["beta"], beta=faces["alpha"])
    text = naming_problem(fits, swapped, motors, CMM_LABELS, "Planes")
    assert text.startswith("Not importable: alpha and beta look swapped against the faces "
                           "picked in Planes (at pose 0 the named planes are ")
    assert text.endswith("Map the CMM's labels so that PLN_A is beta, PLN_B is alpha.")
    # a face not picked (no normal) checks nothing
    assert naming_problem(fits, dict(swapped, gamma=np.zeros(3)), motors, CMM_LABELS,
                          "Planes") == ""


def test_without_motors_the_naming_is_checked_at_pose_0(campaign):
    raw, _ = campaign
    mapping = {label: name for name, label in CMM_LABELS.items()}
    _, fits = check_import(raw, mapping, None, None, Diagnostics())
    faces = {n: fits[0][n].normal for n in PLANE_NAMES}
    swapped = dict(faces, alpha=faces["beta"], beta=faces["alpha"])
    text = naming_problem(fits, swapped, None, CMM_LABELS, "Planes")
    assert "(at pose 0 the named planes are " in text
