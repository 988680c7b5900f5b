"""The paper's per-link identification (eqn 9, nine parameters, c from eqn 7)."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.identify.seed import identify_seed
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.robot.kinematics import inverse_kinematics
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.core.errors import InputError
from tests.engine.test_kinematics import random_poses, skewed_robot


def campaign(truth, count=20, seed=11):
    poses = np.vstack([np.zeros(6), random_poses(count, seed=seed)])
    T = pose_to_matrix(poses)
    return T, inverse_kinematics(truth, T)


def test_exact_poses_recover_the_truth():
    truth = skewed_robot()
    T, h = campaign(truth)
    result = identify_seed(default_nominal(), T, h)
    # Exact data, 21 equations for 9 unknowns per link: the truth to rounding.
    assert np.allclose(result.params.to_vector(), truth.to_vector(), atol=1e-9)
    assert np.allclose(np.linalg.norm(result.params.u, axis=1), 1.0)  # eqn 7
    assert all(fit.rank == 9 and fit.success for fit in result.links)
    assert np.max(np.abs(result.residuals)) < 1e-9


def test_noisy_poses_error_matches_reported_std():
    """Pose noise of 1 um / 20 urad: the errors stay within a few reported sigmas."""
    truth = skewed_robot()
    T, h = campaign(truth, count=40, seed=12)
    rng = np.random.default_rng(5)
    noisy = T.copy()
    noisy[1:, :3, 3] += rng.normal(0, 1e-3, (40, 3))
    noisy[1:, :3, :3] = Rotation.from_rotvec(rng.normal(0, 2e-5, (40, 3))).as_matrix() \
        @ noisy[1:, :3, :3]
    result = identify_seed(default_nominal(), noisy, h)
    z = (result.params.to_vector() - truth.to_vector()) / result.std
    # uz is determined by ux, uy (eqn 7); it is in z too. 60 normalised errors
    # of unit variance: all below 5 sigma, their RMS between 0.3 and 3.
    assert np.all(np.isfinite(z))
    assert np.max(np.abs(z)) < 5.0
    assert 0.3 < np.sqrt(np.mean(z ** 2)) < 3.0


def test_progress_is_reported_and_may_cancel():
    truth = skewed_robot()
    T, h = campaign(truth)
    seen = []
    identify_seed(default_nominal(), T, h, progress=lambda f, m: seen.append(f))
    assert seen[0] == 0.0 and seen[-1] == 1.0 and len(seen) == 7

    class Cancel(Exception):
        pass

    def cancel(fraction, message):
        if fraction > 0.4:
            raise Cancel(message)
    with pytest.raises(Cancel, match="link 4 of 6"):
        identify_seed(default_nominal(), T, h, progress=cancel)


def test_too_few_poses_is_refused():
    T, h = campaign(skewed_robot(), count=8)
    with pytest.raises(InputError, match="more than 9 measured poses"):
        identify_seed(default_nominal(), T, h)


# -- through calibrate(): the twin's probe points, frames (eqns 5-6), held-out verification --

def test_calibrate_seed_on_the_twin_reduces_held_out_errors():
    from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
    from ThreePlanesWorkbench.engine.simulate.twin import make_twin
    from ThreePlanesWorkbench.engine.verify.verification import verify
    twin = make_twin(seed=1)
    h = twin.calibration_motors(20)
    result = calibrate(twin.nominal, twin.measure(h), {k: row for k, row in enumerate(h)},
                       method="seed")
    assert result.method == "seed" and result.poses == list(range(21))
    # Measured bTp(home) is I by construction of the base frame (eqn 6).
    assert np.allclose(result.measured_poses[0], np.eye(4), atol=1e-12)
    desired = twin.random_poses(50, rng=np.random.default_rng(99))
    before = verify(twin.nominal, desired, twin.true_pose).statistics["rms"]
    after = verify(result.params, desired, twin.true_pose).statistics["rms"]
    # The twin's truth is off by the paper's magnitudes: ~100 um before. The
    # paper reports 8-20x (Table II); on this twin the seed gives 7-24x.
    assert np.all(before[:3] > 50.0)
    assert np.all(after < before / 5.0)


def test_poses_that_do_not_determine_the_links_are_warned_about():
    """Translations only: the fit at the calibration poses is ~1.5 um while new poses are
    missed by hundreds of um (77 um / 11.5' in the case that showed it): the paper's method must
    say so, as the full method does; poses that rotate +-4 deg give no warning."""
    from ThreePlanesWorkbench.core.diagnostics import Diagnostics
    from ThreePlanesWorkbench.engine.calibrate.calibration import calibrate
    from ThreePlanesWorkbench.engine.simulate.twin import make_twin
    twin = make_twin(seed=2)
    warned = {}
    for rotation in (0.0, 4.0):
        h = twin.calibration_motors(20, rotation=rotation)
        diagnostics = Diagnostics()
        calibrate(twin.nominal, twin.measure(h), (np.arange(len(h)), h), method="seed",
                  diagnostics=diagnostics)
        warned[rotation] = [t for t in diagnostics.messages() if "do not determine link" in t]
    assert warned[4.0] == []
    assert len(warned[0.0]) == 1
    assert warned[0.0][0].startswith("paper's method: the poses do not determine links "
                                     "1, 2, 3, 4, 5, 6 (condition number up to ")
    assert "weakest: link " in warned[0.0][0] and "rotate the platform more" in warned[0.0][0]
