"""The CMM's plane names checked against the CAD faces: the digital twin's home
measurement against its true plane normals (the model's faces), in another frame."""
import numpy as np

from ThreePlanesWorkbench.engine.measure.campaign_planes import measured_planes
from ThreePlanesWorkbench.engine.measure.plane_labels import (WRONG_NAMING_DEG, naming_check,
                                                              naming_text)
from ThreePlanesWorkbench.engine.simulate.twin import make_twin


def home_normals(seed=2):
    twin = make_twin(seed=seed)
    fits = measured_planes(twin.measure(np.zeros((1, 6))))
    measured = {name: fit.normal for name, fit in fits[0].items()}
    cad = dict(zip(("alpha", "beta", "gamma"), twin.plane_normals))
    return measured, cad


def test_the_right_naming_passes_in_any_frame():
    measured, cad = home_normals()
    assert naming_check(measured, cad) is None
    # the CMM's frame is arbitrary: a turned model frame changes nothing
    turn = np.linalg.qr(np.random.default_rng(1).normal(size=(3, 3)))[0]
    turn *= np.sign(np.linalg.det(turn))
    assert naming_check(measured, {n: turn @ v for n, v in cad.items()}) is None


def test_alpha_and_beta_swapped_are_named():
    measured, cad = home_normals()
    swapped = dict(measured, alpha=measured["beta"], beta=measured["alpha"])
    renaming, given, best = naming_check(swapped, cad)
    assert renaming == {"alpha": "beta", "beta": "alpha", "gamma": "gamma"}
    assert naming_text(renaming) == "alpha and beta look swapped"
    # a swap reverses the corner: tens of degrees off, against the CMM's arc-seconds
    assert given > 10 * WRONG_NAMING_DEG and best < 0.05
