"""The full method's test for motor scale errors, on twins whose motors are known."""
import warnings

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
from ThreePlanesWorkbench.engine.identify import full
from ThreePlanesWorkbench.engine.identify.full_model import FullModel
from ThreePlanesWorkbench.engine.identify.motor_scale import MOTOR_SCALE_SIGMA
from ThreePlanesWorkbench.engine.identify.point_data import gather_points
from ThreePlanesWorkbench.engine.identify.unknowns import track_axes
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning


def scaled_campaign(seed, scale):
    """A twin, the commanded displacements h and probe points taken where the
    motors really went: (1 + scale_i) h_i."""
    twin = make_twin(seed=seed)
    h = twin.calibration_motors(20)
    return twin, h, twin.measure(h * (1.0 + np.asarray(scale)))


def fit_recording(twin, measurements, h):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = full.fit_full(twin.nominal, measurements, list(range(len(h))), h)
    return result, [str(w.message) for w in caught if issubclass(w.category, ThreePlanesWarning)]


def test_scale_columns_match_finite_differences_of_the_model():
    # Independent of the implicit differentiation: move motor i's displacements by
    # (1 + s) and re-solve the forward kinematics, central differences.
    twin, h, m = scaled_campaign(3, np.zeros(6))
    result, _ = fit_recording(twin, m, h)
    data = gather_points(m, list(range(len(h))))
    model = FullModel(h, data, *track_axes(twin.nominal.u)[:2],
                           np.sign(twin.nominal.u[np.arange(6), track_axes(
                               twin.nominal.u)[0]]))
    x, mTb = result.unknowns, result.mTb
    Z = model.motor_scale_jacobian(x, mTb, model.poses(x))
    step = 1e-6
    for i in range(6):
        columns = []
        for sign in (1.0, -1.0):
            factor = np.ones(6)
            factor[i] += sign * step
            moved = FullModel(h * factor, data, model.dominant, model.free, model.signs)
            columns.append(moved.evaluate(x, mTb, moved.poses(x), jacobian=False))
        numeric = (columns[0] - columns[1]) / (2 * step)
        # Central differences of residuals computed to ~1e-12 mm: error ~1e-12/1e-6 mm.
        assert np.max(np.abs(Z[:, i] - numeric)) < 1e-5 * np.max(np.abs(numeric))


@pytest.mark.slow
def test_clean_motors_raise_no_warning_and_the_statistic_is_standard():
    # 30 twins x 6 motors: the scale estimate over its std is a unit normal when the
    # motors are right. Its sample std over 180 values has a relative spread of ~5 %,
    # so [0.75, 1.25] fails only for a wrong std (e.g. SSR vs half-SSR: factor 1.41).
    z = []
    for seed in range(30):
        twin, h, m = scaled_campaign(seed, np.zeros(6))
        result, messages = fit_recording(twin, m, h)
        assert not [t for t in messages if "than its displacements say" in t]
        z.append(result.motor_scale.estimate / result.motor_scale.std)
    z = np.concatenate(z)
    assert np.all(np.isfinite(z))
    assert np.max(np.abs(z)) < MOTOR_SCALE_SIGMA
    assert 0.75 < np.std(z) < 1.25
    assert abs(np.mean(z)) < 0.3     # 4 standard errors of the mean of 180 unit normals


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_one_percent_scale_error_of_motor_3_is_named_and_measured(seed):
    scale = np.zeros(6)
    scale[2] = 0.01
    twin, h, m = scaled_campaign(seed, scale)
    result, messages = fit_recording(twin, m, h)
    named = [t for t in messages if "than its displacements say" in t]
    assert len(named) == 1 and "motor 3 moved" in named[0] and "more than" in named[0]
    assert "axis 3" in named[0]
    test = result.motor_scale
    # The estimate is unbiased to first order: within 4 of its std of the true 1 %.
    assert abs(test.estimate[2] - 0.01) < 4 * test.std[2]
    others = np.delete(np.arange(6), 2)
    assert np.all(test.z[others] < MOTOR_SCALE_SIGMA)


def test_a_motor_that_never_moves_has_no_scale_and_no_warning():
    twin = make_twin(seed=5)
    h = twin.calibration_motors(20)
    h[:, 5] = 0.0          # motor 6 kept at home: its scale cannot show in the data
    m = twin.measure(h)
    result, messages = fit_recording(twin, m, h)
    assert np.isnan(result.motor_scale.estimate[5]) and np.isnan(result.motor_scale.std[5])
    # The moving motors' scales show, each partly absorbed by the geometry.
    assert np.all((result.motor_scale.visible[:5] > 0) & (result.motor_scale.visible[:5] < 1))
    assert not [t for t in messages if "than its displacements say" in t]


def test_the_result_json_carries_the_estimates():
    scale = np.zeros(6)
    scale[0] = -0.01
    twin, h, m = scaled_campaign(4, scale)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = calibrate(twin.nominal, m, (np.arange(len(h)), h), method="full")
    stats = result.to_dict()["statistics"]["motor_scale"]
    assert len(stats["estimate"]) == 6 and len(stats["std"]) == 6 and len(stats["visible"]) == 6
    assert abs(stats["estimate"][0] + 0.01) < 4 * stats["std"][0]
