"""Identifiability figures: closed-form cases, named null spaces, the planner's Jacobian."""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.identify import identifiability as idf
from ThreePlanesWorkbench.engine.identify import unknowns
from ThreePlanesWorkbench.engine.plan import design_jacobian
from ThreePlanesWorkbench.engine.robot.nominal import default_nominal
from ThreePlanesWorkbench.engine.simulate.twin import make_twin


@pytest.fixture(scope="module")
def nominal():
    return default_nominal()


def labels():
    return unknowns.unknown_labels(unknowns.track_axes(default_nominal().u)[1])


def test_orthogonal_columns_have_the_closed_form_figures():
    # Columns orthogonal: after column scaling every singular value is 1, so
    # the condition number is 1, O1 = 1 / sqrt(m), O3 = 1.
    rng = np.random.default_rng(0)
    Q, _ = np.linalg.qr(rng.normal(size=(200, 57)))
    J = Q * rng.uniform(0.001, 1000.0, 57)
    report = idf.analyse(J, labels())
    assert report.rank == 57 and not report.unresolved
    assert report.condition == pytest.approx(1.0)
    assert report.observability["O1"] == pytest.approx(1 / np.sqrt(200))
    assert report.observability["O3"] == pytest.approx(1.0)


def test_two_inseparable_columns_are_named_in_words():
    rng = np.random.default_rng(1)
    names = labels()
    J = rng.normal(size=(300, 57))
    p, b = names.index("link 3 P_z"), names.index("link 3 B_z")
    J[:, b] = -2.0 * J[:, p]               # moving B_z by 1 undoes P_z moving by 2
    report = idf.analyse(J, names)
    assert report.rank == 56 and report.condition == np.inf
    (item,) = report.unresolved
    assert set(item["components"]) == {"link 3 P_z", "link 3 B_z"}
    assert item["phrase"].startswith("link 3: ") and "together" in item["phrase"]
    # Column-scaled: P_z and B_z columns have norms 1 : 2, the scaled null vector is (1, 1)/sqrt2.
    weights = sorted(abs(w) for w in item["components"].values())
    assert weights == pytest.approx([1.0, 1.0])


def test_home_only_determines_the_cmm_frame_and_the_planes_only(nominal):
    # At home the poses do not depend on the robot (FK(0) = I for every closed
    # geometry), so only the 6 + 3 frame and plane unknowns are determined.
    report = design_jacobian.design_report(nominal, np.zeros((3, 6)))
    assert report.rank == unknowns.FRAME_UNKNOWNS + unknowns.PLANE_UNKNOWNS
    assert len(report.unresolved) == unknowns.ROBOT_UNKNOWNS
    assert all(name.startswith("link ") for item in report.unresolved
               for name in item["components"])


def test_pure_vertical_motion_leaves_the_known_combinations_free(nominal):
    # All motors equal: the platform only translates along the parallel tracks.
    # Then raising P_i and B_i of a link together, or tilting a track in its
    # direction of no effect, cannot be seen.
    h = np.outer(np.linspace(-10, 10, 8), np.ones(6))
    report = design_jacobian.design_report(nominal, h)
    assert report.rank < unknowns.UNKNOWNS
    phrases = " | ".join(item["phrase"] for item in report.unresolved)
    assert "B_z and P_z together" in phrases or "P_z and B_z together" in phrases
    assert "u_x and u_y together" in phrases or "u_y and u_x together" in phrases


def test_random_poses_determine_everything(nominal):
    twin = make_twin(seed=0)
    report = design_jacobian.design_report(nominal, twin.calibration_motors(20))
    assert report.rank == unknowns.UNKNOWNS and not report.unresolved
    assert 1 < report.condition < 1e4 and report.observability["O1"] > 0
    assert len(report.weak) == 3 and report.summary().startswith("rank 57 of 57")


def test_design_jacobian_is_whitened_and_maps_to_the_60_vector(nominal):
    twin = make_twin(seed=2, noise_um=0.0)
    h = twin.calibration_motors(4)
    jacobian = design_jacobian.full_method_jacobian(nominal, h, noise_um=2.0)
    assert isinstance(jacobian, design_jacobian.DesignJacobian)
    assert jacobian.blocks.shape == (5, 12, unknowns.UNKNOWNS)
    np.testing.assert_array_equal(jacobian.interest, np.arange(unknowns.ROBOT_UNKNOWNS))
    # Whitened by the noise: 2 um = 0.002 mm.
    raw, _, _ = design_jacobian.model_jacobian(nominal, h)
    np.testing.assert_allclose(jacobian.blocks, raw / 0.002)
    # to_parameters is the derivative of the 60-vector: check by a small step.
    dominant, free = unknowns.track_axes(nominal.u)
    signs = np.sign(nominal.u[np.arange(6), dominant])
    x = unknowns.unknowns_from_robot(nominal, free)
    step = np.random.default_rng(3).normal(size=unknowns.ROBOT_UNKNOWNS) * 1e-6
    moved = unknowns.robot_from_unknowns(x + step, dominant, free, signs).to_vector()
    here = unknowns.robot_from_unknowns(x, dominant, free, signs).to_vector()
    np.testing.assert_allclose(moved - here, jacobian.to_parameters[:, :48] @ step,
                               atol=1e-11)
    assert not jacobian.to_parameters[:, 48:].any()


def test_one_more_pose_raises_the_rank_by_six_at_most(nominal):
    # The bound more_poses_needed relies on, checked on the full method's own Jacobian:
    # poses added one at a time to home never raise its rank by more than 6.
    twin = make_twin(seed=4)
    h = twin.calibration_motors(12, rng=np.random.default_rng(8))
    ranks = [design_jacobian.design_report(nominal, h[:k]).rank for k in range(1, len(h) + 1)]
    steps = np.diff(ranks)
    assert steps.max() <= idf.EQUATIONS_PER_POSE and ranks[-1] == 57
    for k, rank in enumerate(ranks[:-1], start=1):
        # the poses still to come do determine everything, and not fewer than the bound says
        assert len(h) - k >= idf.more_poses_needed(rank, 57)
    assert idf.more_poses_needed(39, 57) == 3 and idf.more_poses_needed(57, 57) == 0
