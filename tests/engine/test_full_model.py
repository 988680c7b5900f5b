"""The full method's model: its analytic Jacobian against the residuals' own differences."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ThreePlanesWorkbench.engine.identify.full import fit_full
from ThreePlanesWorkbench.engine.identify.full_model import FullModel
from ThreePlanesWorkbench.engine.identify.point_data import gather_points
from ThreePlanesWorkbench.engine.identify.unknowns import UNKNOWNS, track_axes, unknown_labels
from ThreePlanesWorkbench.engine.simulate.twin import make_twin


@pytest.fixture(scope="module")
def fitted():
    """A twin, its 20 poses' displacements and points, and the full method's fit of them:
    the Jacobian is checked where a calibration ends."""
    twin = make_twin(seed=11)
    h = twin.calibration_motors(20)
    m = twin.measure(h)
    return twin, h, m, fit_full(twin.nominal, m, list(range(len(h))), h)


def test_analytic_jacobian_matches_central_differences(fitted):
    twin, h, m, result = fitted
    dominant, free = track_axes(twin.nominal.u)
    signs = np.sign(twin.nominal.u[np.arange(6), dominant])
    data = gather_points(m, list(range(len(h))))
    model = FullModel(h, data, dominant, free, signs)
    x0, mTb0 = result.unknowns, result.mTb

    def residuals(z):
        x = x0.copy()
        x[:48] += z[:48]
        x[54:] += z[54:]
        motion = np.eye(4)
        motion[:3, :3] = Rotation.from_rotvec(z[51:54]).as_matrix()
        motion[:3, 3] = z[48:51]
        return model.evaluate(x, mTb0 @ motion, model.poses(x, T0=result.poses), jacobian=False)

    _, J = model.evaluate(x0, mTb0, result.poses)
    step = 1e-5
    for k in range(UNKNOWNS):
        e = np.zeros(UNKNOWNS)
        e[k] = step
        column = (residuals(e) - residuals(-e)) / (2 * step)
        # Central differences are exact to O(step^2) ~ 1e-10 relative here.
        np.testing.assert_allclose(J[:, k], column, rtol=0, atol=1e-7 * np.abs(J).max(),
                                   err_msg=unknown_labels(free)[k])
