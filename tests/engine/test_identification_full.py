"""The full identification on the digital twin, whose truth is known."""
import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
from ThreePlanesWorkbench.engine.identify import full
from ThreePlanesWorkbench.engine.identify.rejection import RESIDUAL_FLOOR_MM
from ThreePlanesWorkbench.engine.identify.unknowns import UNKNOWNS, plane_angles
from ThreePlanesWorkbench.engine.robot.kinematics import forward_kinematics
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.core.diagnostics import Diagnostics, ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.core.points import Measurements, PlanePoints


#: u_z of each (vertical) track is fixed by |u| = 1 to second order: its error and
#: std are tiny and not Gaussian, so comparisons use the 54 other parameters.
FIRST_ORDER = np.array([k % 10 != 8 for k in range(60)])


def campaign(seed, poses=20, **kwargs):
    twin = make_twin(seed=seed, **kwargs)
    h = twin.calibration_motors(poses)
    return twin, h


def fit(twin, measurements, h, **kwargs):
    return full.fit_full(twin.nominal, measurements, list(range(len(h))), h, **kwargs)


@pytest.fixture(scope="module")
def solved():
    twin, h = campaign(11)
    m = twin.measure(h)
    return twin, h, m, fit(twin, m, h)


def test_recovers_the_truth_within_its_reported_uncertainty(solved):
    twin, h, m, result = solved
    err = result.params.to_vector() - twin.truth.to_vector()
    z = err / result.std
    first_order = FIRST_ORDER
    # Normalised errors of 54 parameters: RMS near 1 and none beyond 4.5 sigma.
    assert 0.6 < np.sqrt(np.mean(z[first_order] ** 2)) < 1.5
    assert np.max(np.abs(z[first_order])) < 4.5
    # The truth is 1-2 mm from the nominal; the estimate within ~0.1 mm of it.
    assert np.max(np.abs(err)) < 0.5
    # CMM frame and planes: the truth within 4.5 reported sigma.
    dt = np.linalg.inv(result.mTb) @ twin.mTb            # base-frame motion to the truth
    assert np.all(np.abs(dt[:3, 3]) < 4.5 * result.mTb_std[:3])
    w = Rotation.from_matrix(dt[:3, :3]).as_rotvec()
    assert np.all(np.abs(w) < 4.5 * result.mTb_std[3:])
    angles = plane_angles(twin.plane_normals)
    assert np.all(np.abs(plane_angles(result.plane_normals) - angles)
                  < 4.5 * result.plane_std)
    # Residuals are the 1 um CMM noise along the normals.
    assert 0.8e-3 < result.rms < 1.2e-3
    assert result.rank == UNKNOWNS and not result.outliers


def test_sigma_is_ssr_over_m_minus_n_and_home_closes(solved):
    twin, h, m, result = solved
    r = result.residuals[result.kept]
    assert result.dof == len(r) - UNKNOWNS
    assert result.sigma == pytest.approx(np.sqrt(r @ r / result.dof), rel=1e-12)
    # SPEC: the base frame is the platform at home, FK(h = 0) = I exactly.
    np.testing.assert_allclose(result.params.home_closure(), 0.0, atol=1e-12)
    np.testing.assert_allclose(forward_kinematics(result.params, np.zeros(6)), np.eye(4),
                               atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(result.params.u, axis=1), 1.0, atol=1e-12)


def test_mis_touches_are_found_reported_and_dropped():
    twin, h = campaign(12)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = twin.measure(h, outliers=3, outlier_um=30.0, rng=np.random.default_rng(5))
        result = fit(twin, m, h)
    injected = sorted(twin.injected_outliers)
    found = sorted((o["pose"], o["plane"], o["index"]) for o in result.outliers)
    assert found == injected
    assert all(25 < abs(o["residual_um"]) < 35 for o in result.outliers)
    assert any(issubclass(w.category, ThreePlanesWarning) and "left out" in str(w.message)
               for w in caught)
    # The final fit is the clean refit: the same as fitting without those points.
    clean = Measurements()
    for p in m.planes:
        drop = [i for (pose, label, i) in injected if pose == p.pose and label == p.label]
        keep = np.setdiff1d(np.arange(len(p.xyz)), drop)
        clean.add(PlanePoints(p.pose, p.label, p.xyz[keep], p.ijk[keep], source="twin"))
    reference = fit(twin, clean, h, reject_sigma=np.inf)
    # Both fits stop where the forward kinematics' 1e-12 mm precision stops every
    # step: within ~1e-4 of a standard deviation of the same optimum.
    diff = np.abs(result.params.to_vector() - reference.params.to_vector())
    assert np.all(diff[FIRST_ORDER] < 1e-4 * reference.std[FIRST_ORDER])
    np.testing.assert_allclose(result.std, reference.std, rtol=1e-4)


@pytest.mark.slow
def test_reported_std_matches_the_monte_carlo_spread():
    # One twin, 40 noise draws of the same campaign: the sample spread of each
    # parameter against the std the method reports. A sigma^2 from scipy's
    # cost (half the SSR) would give a ratio of 0.71, a missing sqrt far off.
    twin, h = campaign(13, poses=14)
    twin.true_pose = _cached(twin.true_pose)
    estimates, reported = [], []
    for draw in range(40):
        result = fit(twin, twin.measure(h, rng=np.random.default_rng(100 + draw)), h,
                     reject_sigma=np.inf)
        estimates.append(result.params.to_vector())
        reported.append(result.std)
    estimates, reported = np.array(estimates), np.array(reported)
    first_order = FIRST_ORDER
    ratio = estimates[:, first_order].std(axis=0, ddof=1) / reported[:, first_order].mean(axis=0)
    # Pooled over 54 parameters the ratio is known to a few percent; each one to ~11%.
    pooled = np.sqrt(np.mean(ratio ** 2))
    assert 0.85 < pooled < 1.15, pooled
    assert np.all((ratio > 0.6) & (ratio < 1.5)), ratio
    # And the estimator is unbiased: the mean error is small against the spread.
    bias = (estimates.mean(axis=0) - twin.truth.to_vector())[first_order]
    assert np.sqrt(np.mean((bias / reported[0, first_order]) ** 2)) < 1.5


def _cached(true_pose):
    memo = {}

    def wrapper(h, T0=None):
        key = np.asarray(h).tobytes()
        if key not in memo:
            memo[key] = true_pose(h, T0)
        return memo[key]
    return wrapper


def test_progress_is_reported_and_can_cancel(solved):
    twin, h, m, _ = solved
    calls = []
    fit(twin, m, h, progress=lambda fraction, message: calls.append((fraction, message)))
    fractions = [f for f, _ in calls]
    assert calls and fractions == sorted(fractions) and all(0 <= f <= 1 for f in fractions)
    assert "iteration" in calls[0][1] and calls[-1][0] == 1.0

    class Cancelled(Exception):
        pass

    def cancel(fraction, message):
        raise Cancelled()
    with pytest.raises(Cancelled):
        fit(twin, m, h, progress=cancel)


def test_bad_input_is_an_input_error():
    twin, h = campaign(14, poses=3)
    m = twin.measure(h)
    with pytest.raises(InputError, match="more than 57 probe points"):
        fit(twin, Measurements([p for p in m.planes if p.pose < 2]), h[:2])
    unmapped = Measurements([PlanePoints(p.pose, "PLN" + p.label, p.xyz, p.ijk, source="f.csv",
                                         lines=list(range(1, 5))) for p in m.planes])
    with pytest.raises(InputError, match="not alpha, beta or gamma") as info:
        fit(twin, unmapped, h)
    assert info.value.file == "f.csv"
    only_fitted = Measurements(list(m.planes))
    first = only_fitted.planes[0]
    only_fitted.planes[0] = PlanePoints(first.pose, first.label, np.zeros((0, 3)),
                                        fitted=(first.xyz[0], first.ijk[0]))
    with pytest.raises(InputError, match="needs the probe points"):
        fit(twin, only_fitted, h)


def test_calibrate_dispatches_to_the_full_method(solved):
    twin, h, m, result = solved
    out = calibrate(twin.nominal, m, (np.arange(len(h)), h), method="full")
    assert out.method == "full" and out.details.rank == UNKNOWNS
    np.testing.assert_allclose(out.params.to_vector(), result.params.to_vector(), atol=1e-9)
    assert out.identifiability["rank"] == UNKNOWNS
    assert out.statistics["residual_rms_um"] == pytest.approx(result.rms * 1e3)
    data = out.to_dict()
    assert data["method"] == "full" and len(data["std"]["links"]) == 6


def test_ball_centres_without_probe_vectors_give_the_same_fit(solved):
    # Uncompensated points are ball centres one radius off the surface, outward;
    # without i,j,k the start values take the normals' signs from the corner.
    twin, h, m, result = solved
    radius = 1.5
    centres = Measurements([PlanePoints(p.pose, p.label, p.xyz + radius * p.ijk, None,
                                        source="twin", compensated=False, probe_radius=radius)
                            for p in m.planes])
    other = fit(twin, centres, h)
    diff = np.abs(other.params.to_vector() - result.params.to_vector())
    assert np.all(diff[FIRST_ORDER] < 1e-4 * result.std[FIRST_ORDER])
    np.testing.assert_allclose(other.residuals, result.residuals, atol=1e-7)  # 1e-4 of the noise


def test_gross_errors_are_set_aside_before_the_first_fit():
    twin, h = campaign(21)
    # Mis-touches of 5 mm, and the beta and gamma labels swapped at pose 5:
    # without the pre-screen the first fit would be dragged far off.
    m = twin.measure(h, outliers=3, outlier_um=5000.0, rng=np.random.default_rng(2))
    swap = {"beta": "gamma", "gamma": "beta"}
    mixed = Measurements([PlanePoints(p.pose, swap.get(p.label, p.label) if p.pose == 5 else p.label,
                                      p.xyz, p.ijk, source="twin") for p in m.planes])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = fit(twin, mixed, h)
    found = {(o["pose"], o["plane"], o["index"]) for o in result.outliers}
    expected = set(twin.injected_outliers) | {(5, name, i) for name in ("beta", "gamma")
                                               for i in range(4)}
    assert found == expected
    assert result.rms < 1.2e-3


def test_data_that_do_not_belong_together_are_refused_or_warned():
    twin, h = campaign(22)
    m = twin.measure(h)
    shuffled = h[np.r_[0, np.arange(len(h) - 1, 0, -1)]]     # motors of other poses
    with pytest.raises(InputError, match="do not fit the robot model"):
        fit(twin, m, shuffled)
    # A 2% gain error of every motor is outside the geometric model (|u| = 1): the fit
    # still runs, and says that the points fit their planes much better than the model.
    found = Diagnostics()
    result = fit(twin, m, 1.02 * h, reject_sigma=np.inf, diagnostics=found)
    assert any("errors the geometric model lacks" in text for text in found.messages())
    assert result.sigma > 3 * result.flatness_sigma


def test_noise_free_points_converge_without_warnings():
    """A twin at 0 um: the fit stops at the numerical floor instead of chasing 1e-13 mm
    residuals (it used to reject points, run 300 iterations and warn three times)."""
    twin, h = campaign(12, poses=12, noise_um=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ThreePlanesWarning)
        result = fit(twin, twin.measure(h), h)
    assert result.outliers == [] and result.rounds == 1
    assert result.rms < RESIDUAL_FLOOR_MM
    # Noise-free points determine the truth to far below a micrometre; the bound is
    # loose against the floor's 1 nm, u_z aside (fixed by |u| = 1, see FIRST_ORDER).
    error = result.params.to_vector() - twin.truth.to_vector()
    assert np.abs(error[FIRST_ORDER]).max() < 1e-5


def test_poses_that_move_one_motor_only_fit_with_a_rank_warning():
    """Only link 1 moves: the other tracks' directions leave zero Jacobian columns. The
    normal equations are singular (this raised LinAlgError); the fit now ends with the
    rank warning, and the points still fit to the noise."""
    twin = make_twin(seed=3)
    h = np.zeros((13, 6))
    h[1:, 0] = np.random.default_rng(0).uniform(-20.0, 20.0, 12)
    found = Diagnostics()
    result = fit(twin, twin.measure(h), h, diagnostics=found)
    assert any("only 44 of 57 combinations" in text for text in found.messages())
    assert result.rank == 44
    assert result.rms < 1.5e-3  # the twin's 1 um noise
