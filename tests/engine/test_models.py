"""Models beyond the 60 parameters: drive model, compliance, drift, adequacy.

Compared with the twin's known truth (engine/simulate/twin_effects.py, its own solver
and parametrisation) and, for the Jacobians, with central finite differences
of the model's own residuals.
"""
import json
import warnings

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.calibrate.model_calibration import calibrate_model
from ThreePlanesWorkbench.engine.identify.model_kinematics import (model_forward_kinematics,
                                                                   model_inverse_kinematics,
                                                                   models_of)
from ThreePlanesWorkbench.engine.identify.models import ModelTerms, motion_state
from ThreePlanesWorkbench.engine.identify.point_data import gather_points
from ThreePlanesWorkbench.engine.identify.unknowns import UNKNOWNS, track_axes, unknowns_from_robot
from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.plan.design_jacobian import model_jacobian
from ThreePlanesWorkbench.engine.plan.drive_planning import order_for_drives
from ThreePlanesWorkbench.engine.robot.compliance import force_ratios
from ThreePlanesWorkbench.engine.robot.drive_model import DriveModel, last_directions
from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.engine.simulate.twin_effects import (TwinDrift, make_effects_twin,
                                                               random_drives, random_load)
from ThreePlanesWorkbench.core.diagnostics import Diagnostics
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters, write_result


def campaign(seed, drives=False, load=False, drift=None, poses=60, homes=()):
    rng = np.random.default_rng(100 + seed)
    twin = make_effects_twin(seed, drives=random_drives(rng) if drives else None,
                             load=random_load(rng) if load else None, drift=drift)
    h = twin.calibration_motors(poses)
    for k in sorted(homes, reverse=True):
        h = np.insert(h, k, 0.0, axis=0)
    return twin, h, twin.measure(h)


def calibrated(twin, h, measurements, model, **options):
    """The result and its diagnostics' messages (the caller's list, kept by the result)."""
    found = Diagnostics()
    result = calibrate_model(twin.nominal, measurements, (np.arange(len(h)), h), model=model,
                             screw_pitch_mm=5.0, gravity=(0.0, -1.0, 0.0), diagnostics=found,
                             **options)
    assert list(result.diagnostics) == list(found)
    return result, [d.message for d in found]


def test_last_directions_follow_the_rows_from_home_reached_moving_negative():
    h = np.array([[0.0, 1, -1, 0, 0, 0], [2.0, 1, -2, 0, 0, 0], [1.0, 1, -1, 0, 0, 0]])
    up = last_directions(h)
    np.testing.assert_array_equal(up[:, 0], [0, 1, 0])     # home, up, down
    np.testing.assert_array_equal(up[:, 1], [1, 1, 1])     # a motor that stops keeps it
    np.testing.assert_array_equal(up[:, 2], [0, 0, 1])
    np.testing.assert_array_equal(up[:, 3], [0, 0, 0])


def test_drive_model_is_zero_at_home_and_its_inverse_is_sequence_aware():
    rng = np.random.default_rng(1)
    drive = DriveModel(5.0, rng.normal(0, 1e-3, 6), rng.normal(0, 2e-3, (6, 2)),
                       rng.normal(0, 2e-3, (6, 2)), rng.uniform(4e-3, 8e-3, 6))
    assert np.all(drive.carriage(np.zeros(6), np.zeros(6)) == 0.0)
    target = rng.uniform(-10, 10, (30, 6))
    commands, consistent = drive.commands_for(target)
    assert consistent.all()
    np.testing.assert_allclose(drive.carriage(commands, last_directions(commands)), target,
                               atol=1e-12)
    # The same target reached from the other side needs a command one backlash away.
    c_up, _ = drive.commands_for(np.array([[-1.0] * 6, [1.0] * 6]))
    c_down, _ = drive.commands_for(np.array([[3.0] * 6, [1.0] * 6]))
    np.testing.assert_allclose(drive.carriage(c_up[1], 1.0) - drive.carriage(c_up[1], 0.0),
                               drive.backlash)
    assert np.all(c_up[1] < c_down[1])


def test_drive_model_of_the_twin_matches_its_amplitude_and_phase_form():
    twin, h, _ = campaign(2, drives=True, poses=10)
    d = twin.drives
    model = DriveModel(d.pitch_mm, d.scale, d.amplitude_mm * np.cos(d.phase_rad),
                       d.amplitude_mm * np.sin(d.phase_rad), d.backlash_mm)
    np.testing.assert_allclose(model.carriage(h, last_directions(h)), d.carriage(h), atol=1e-13)


def test_link_forces_balance_the_load_as_the_twin_solves_them():
    twin, h, _ = campaign(4, load=True, poses=5)
    T = twin.true_pose(h)
    carriage = twin.carriages(h)
    phi0, Phi = force_ratios(twin.truth, T, twin.load.gravity)
    for k in range(len(h)):
        forces = twin.load.forces(twin.truth, T[k, :3, :3], T[k, :3, 3], carriage[k])
        # The estimators close the links rigidly; the twin's loaded links are ~0.3 mm
        # shorter, which turns the link lines by ~1e-3 of the forces.
        np.testing.assert_allclose((phi0[k] + Phi[k] @ twin.load.centre_mm) * twin.load.weight_n,
                                   forces, rtol=0, atol=2e-3 * np.abs(forces).max())


def jacobian_errors(loaded):
    """Largest |analytic - central difference| over each checked column, relative to the
    column's largest entry, for a model with drives (2 harmonics), drift and, when
    ``loaded``, compliance."""
    twin, h, m = campaign(3, drives=True, load=loaded, poses=12, homes=(6,))
    poses = list(range(len(h)))
    up, tau = motion_state((np.arange(len(h)), h), poses)
    terms = ModelTerms(up, tau, pitch_mm=5.0, harmonics=2, drift=True,
                       gravity=np.array([0.0, -1.0, 0.0]) if loaded else None)
    data = gather_points(m, poses)
    dominant, free = track_axes(twin.nominal.u)
    signs = np.sign(twin.nominal.u[np.arange(6), dominant])
    model = terms.model(h, data, dominant, free, signs)
    rng = np.random.default_rng(0)
    x = np.concatenate([unknowns_from_robot(twin.truth, free), np.zeros(6),
                        [0.26, 0.23, 0.26], rng.normal(0, 2e-3, terms.count)])
    c = UNKNOWNS + terms.drive_count
    # A session's drift (5 um, 50 urad): its columns drop terms of that relative size.
    x[-6:] = [5e-3, -3e-3, 2e-3, 5e-5, -2e-5, 3e-5]
    steps = np.full(len(x), 1e-6)
    if loaded:
        x[c:c + 6] = rng.uniform(0.2, 0.4, 6)          # kappa, mm
        x[c + 6:c + 9] = [10.0, -20.0, 15.0]           # centre of mass, mm
        steps[c:c + 6], steps[c + 6:c + 9] = 1e-4, 1e-2
    mTb = twin.mTb
    T = model.poses(x)
    _, J = model.evaluate(x, mTb, T)

    def residuals(xv):
        return model.evaluate(xv, mTb, model.poses(xv, T0=T), jacobian=False)

    worst = {}
    for j in list(range(UNKNOWNS, len(x))) + [0, 4, 7, 20]:
        xp, xm = x.copy(), x.copy()
        xp[j] += steps[j]
        xm[j] -= steps[j]
        numeric = (residuals(xp) - residuals(xm)) / (2 * steps[j])
        worst[j] = np.abs(J[:, j] - numeric).max() / np.abs(numeric).max()
    return worst


def test_drive_and_drift_jacobian_matches_finite_differences():
    worst = jacobian_errors(loaded=False)
    drift = [worst.pop(j) for j in sorted(worst)[-6:]]
    assert max(worst.values()) < 1e-5, worst
    assert max(drift) < 2e-4, drift


def test_compliance_jacobian_matches_finite_differences_to_the_neglected_term():
    # Left out of the analytic columns (engine/identify/models.py): the link
    # forces' change with the pose, kappa x d phi / d pose ~ 0.3 mm x 1e-2 / mm here.
    worst = jacobian_errors(loaded=True)
    assert max(worst.values()) < 1e-2, worst


def test_drive_calibration_recovers_the_twins_drives_and_poses():
    twin, h, m = campaign(1, drives=True)
    # Every unknown estimated (no selection): unbiased within its standard deviation.
    result, messages = calibrated(twin, h, m, "drive", select_terms=False)
    drive, compliance = models_of(result.params)
    assert compliance is None
    std = result.statistics["model"]["drive"]
    d = twin.drives
    lead_sin = (d.amplitude_mm * np.cos(d.phase_rad))[:, 0]
    for estimate, truth, sd in (
            (drive.backlash, d.backlash_mm, np.array(std["backlash_std_um"]) * 1e-3),
            (drive.scale, d.scale, np.array(std["scale_std_ppm"]) * 1e-6),
            (drive.sin[:, 0], lead_sin, np.array(std["lead_sin_std_um"])[:, 0] * 1e-3)):
        assert np.all(np.abs(estimate - truth) < 4.5 * sd), (estimate, truth, sd)
    # The model's poses at the calibration commands against the twin's true poses.
    T = model_forward_kinematics(result.params, h, drive)
    true = twin.true_pose(h)
    error = np.linalg.norm(T[:, :3, 3] - true[:, :3, 3], axis=1)
    assert np.sqrt(np.mean(error ** 2)) < 1.5e-3
    assert not any("model adequacy" in msg for msg in messages)


def test_term_selection_keeps_what_the_robot_has_and_fixes_what_it_lacks():
    twin, h, m = campaign(1, drives=True)
    result, _ = calibrated(twin, h, m, "drive")
    fixed = result.statistics["model"]["drive"] and result.statistics["model"].get(
        "fixed_at_zero", [])
    assert not any("backlash" in label for label in fixed)      # 4-8 um, 0.3 um std
    clean, h, m = campaign(5)
    result, messages = calibrated(clean, h, m, "drive,compliance")
    fixed = result.statistics["model"]["fixed_at_zero"]
    assert len(fixed) >= 24           # of 33: at p = 0.01 a clean robot keeps few groups
    assert any(msg.startswith("model: ") and "fixed at zero" in msg for msg in messages)


def test_geometric_calibration_of_a_robot_with_drive_errors_is_flagged_with_the_drives():
    twin, h, m = campaign(1, drives=True)
    result, messages = calibrated(twin, h, m, "geometric")
    adequacy = [msg for msg in messages if msg.startswith("model adequacy")]
    assert len(adequacy) == 1 and "drive errors" in adequacy[0]
    assert result.statistics["adequacy"]["fits"] is False
    assert "drive_model" not in result.params.extra


def test_a_clean_twin_passes_the_adequacy_check():
    twin, h, m = campaign(5)
    result, messages = calibrated(twin, h, m, "geometric")
    assert result.statistics["adequacy"]["fits"] is True
    assert not any("model adequacy" in msg for msg in messages)
    stated, _ = calibrated(twin, h, m, "geometric", cmm_noise_um=1.0)
    assert stated.statistics["adequacy"]["noise_source"] == "stated CMM noise"
    assert stated.statistics["adequacy"]["fits"] is True


def test_compliance_calibration_predicts_the_loaded_twin():
    twin, h, m = campaign(2, load=True)
    geometric, _ = calibrated(twin, h, m, "geometric")
    result, _ = calibrated(twin, h, m, "compliance")
    _, compliance = models_of(result.params)
    assert np.all(compliance.kappa > 0)
    desired = pose_to_matrix(twin.random_poses(30, rng=np.random.default_rng(7)))
    errors = {}
    for name, r in (("geometric", geometric), ("compliance", result)):
        drive, comp = models_of(r.params)
        commands, _ = model_inverse_kinematics(r.params, desired, drive, comp)
        reached = twin.true_pose(commands)
        errors[name] = np.sqrt(np.mean(np.sum((reached[:, :3, 3] - desired[:, :3, 3]) ** 2, 1)))
    assert errors["compliance"] < errors["geometric"] / 2.5, errors
    assert "only compliance x load products are identifiable" in \
        result.statistics["model"]["compliance"]["note"]


def test_drift_from_repeated_homes_is_estimated_and_removed():
    drift = TwinDrift(np.array([3e-3, -4e-3, 1e-3]), np.array([2e-5, -1e-5, 3e-5]))
    twin, h, m = campaign(6, drift=drift, poses=40, homes=(20, 40))
    h = np.vstack([h, np.zeros((1, 6))])
    m = twin.measure(h)
    result, messages = calibrated(twin, h, m, "geometric")
    found = result.statistics["model"]["drift"]
    np.testing.assert_allclose(found["dt_um"], drift.dt_mm * 1e3,
                               atol=4.5 * max(found["dt_std_um"]))
    assert any(msg.startswith("drift: the CMM-to-base transform moved") for msg in messages)


def test_parameters_json_keeps_the_models_as_added_keys(tmp_path):
    twin, h, m = campaign(1, drives=True, poses=30)
    result, _ = calibrated(twin, h, m, "drive")
    path = tmp_path / "R.json"
    write_result(str(path), result)
    data = json.loads(path.read_text())
    assert data["model"] == "geometric,drive" and data["drive_model"]["pitch_mm"] == 5.0
    params = read_parameters(str(path))
    drive, _ = models_of(params)
    np.testing.assert_array_equal(drive.to_vector(), models_of(result.params)[0].to_vector())
    desired = pose_to_matrix(twin.random_poses(10, rng=np.random.default_rng(3)))
    commands, _ = model_inverse_kinematics(params, desired, drive)
    np.testing.assert_allclose(model_forward_kinematics(params, commands, drive), desired,
                               atol=1e-9)


def test_model_options_are_checked():
    twin, h, m = campaign(1, poses=8)
    with pytest.raises(InputError, match="screw pitch"):
        calibrate_model(twin.nominal, m, (np.arange(len(h)), h), model="drive")
    with pytest.raises(InputError, match="gravity"):
        calibrate_model(twin.nominal, m, (np.arange(len(h)), h), model="compliance")
    with pytest.raises(InputError, match="unknown model term"):
        calibrate_model(twin.nominal, m, (np.arange(len(h)), h), model="thermal")


def backlash_of_ordered_design(params, ordered):
    """Independently of order_for_drives: the full design Jacobian of the poses ``ordered``
    (K, 6) as driven, column-scaled, by SVD: ``(std (6,) mm, undetermined (6,) bool, rank)``
    of the motors' backlash. A backlash with a component in the null space is
    undetermined; the others' variances are the same from any generalised inverse
    (estimable combinations), here the SVD's over the non-zero singular values."""
    terms = ModelTerms(last_directions(ordered), np.linspace(0, 1, len(ordered)), pitch_mm=5.0)
    blocks, labels, _ = model_jacobian(params, ordered, extension=terms)
    J = blocks.reshape(-1, blocks.shape[-1]) / 1e-3
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    _, s, Vt = np.linalg.svd(J / scale)
    rank = int(np.count_nonzero(s > 1e-9 * s[0]))
    backlash = [labels.index(f"motor {i + 1} backlash") for i in range(6)]
    undetermined = np.linalg.norm(Vt[rank:, backlash], axis=0) > 1e-6
    variance = (Vt[:rank, backlash] ** 2 / s[:rank, None] ** 2).sum(axis=0) / scale[backlash] ** 2
    return np.sqrt(variance), undetermined, rank


def test_drive_plan_order_and_its_backlash_uncertainty_agree_with_the_full_design():
    twin, h, _ = campaign(2, poses=15)
    design = order_for_drives(twin.nominal, h, 5.0, orders=40, rng=np.random.default_rng(1))
    assert design.order[0] == 0 and sorted(design.order) == list(range(len(h)))
    assert np.all(np.isfinite(design.std)) and np.all(np.isfinite(design.std_planned))
    assert np.sum(design.std ** 2) <= np.sum(design.std_planned ** 2)
    # Independently: the design Jacobian of the poses in that order, its covariance by a
    # pinv of the whole information matrix (full rank here: the values of before the
    # rank-deficient case was handled), and by SVD.
    ordered = h[design.order]
    terms = ModelTerms(last_directions(ordered), np.linspace(0, 1, len(h)), pitch_mm=5.0)
    blocks, labels, _ = model_jacobian(twin.nominal, ordered, extension=terms)
    J = blocks.reshape(-1, blocks.shape[-1]) / 1e-3
    covariance = np.linalg.pinv(J.T @ J)
    backlash = [labels.index(f"motor {i + 1} backlash") for i in range(6)]
    np.testing.assert_allclose(design.std, np.sqrt(np.diag(covariance)[backlash]), rtol=1e-4)
    for order, std in ((design.order, design.std), (np.arange(len(h)), design.std_planned)):
        expected, undetermined, rank = backlash_of_ordered_design(twin.nominal, h[order])
        assert rank == J.shape[1] and not undetermined.any()
        np.testing.assert_allclose(std, expected, rtol=1e-6)


def test_drive_plan_of_too_few_poses_leaves_every_backlash_undetermined_not_nan():
    # 12 poses (home and 11) determine 75 of the 81 unknowns (6 per further pose): the
    # geometry and the other drive terms explain every motor's backlash (the plan command's
    # --count 12 case), whatever the order.
    twin = make_effects_twin(2)
    h = twin.calibration_motors(11)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's "invalid value in sqrt" included
        design = order_for_drives(twin.nominal, h, 5.0, orders=40,
                                  rng=np.random.default_rng(1))
    assert not np.isnan(design.std).any() and not np.isnan(design.std_planned).any()
    _, undetermined, rank = backlash_of_ordered_design(twin.nominal, h[design.order])
    assert rank == design.report.rank == 75 and undetermined.all()
    np.testing.assert_array_equal(design.std, np.inf)
    np.testing.assert_array_equal(design.std_planned, np.inf)


def test_drive_plan_names_the_one_backlash_its_order_leaves_undetermined():
    # Motor 4 reached moving down at every pose (its displacement falls pose after pose):
    # its backlash is never seen in the plan's own order; the other five are determined.
    twin = make_effects_twin(2)
    h = twin.calibration_motors(14)
    h[1:, 3] = -np.linspace(2.0, 20.0, len(h) - 1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        as_planned = order_for_drives(twin.nominal, h, 5.0, orders=0)
    expected, undetermined, rank = backlash_of_ordered_design(twin.nominal, h)
    np.testing.assert_array_equal(undetermined, [False, False, False, True, False, False])
    assert rank == as_planned.report.rank == as_planned.report.unknowns - 1
    np.testing.assert_array_equal(as_planned.std, as_planned.std_planned)
    assert as_planned.std[3] == np.inf
    np.testing.assert_allclose(as_planned.std[~undetermined], expected[~undetermined],
                               rtol=1e-6)
    # ... the motor the identifiability warning names, and no other motor's backlash.
    named = {label for item in as_planned.report.unresolved for label in item["components"]
             if label.endswith("backlash")}
    assert named == {"motor 4 backlash"}
    # Searching orders, one that determines every backlash beats any that leaves one out.
    searched = order_for_drives(twin.nominal, h, 5.0, orders=40, rng=np.random.default_rng(1))
    assert np.isfinite(searched.std).all() and searched.std_planned[3] == np.inf
    assert searched.report.rank == searched.report.unknowns
    np.testing.assert_allclose(searched.std,
                               backlash_of_ordered_design(twin.nominal, h[searched.order])[0],
                               rtol=1e-6)


def test_session_moves_use_the_drive_model_of_the_parameters():
    from ThreePlanesWorkbench.engine.robot.kinematics import inverse_kinematics
    from ThreePlanesWorkbench.motion.safety import MotionLimits, displacements_for_poses
    twin, h, m = campaign(1, drives=True, poses=30)
    result, _ = calibrated(twin, h, m, "drive")
    params = RobotParameters.from_dict(json.loads(json.dumps(result.to_dict())))
    vectors = twin.random_poses(6, rng=np.random.default_rng(4))
    limits = MotionLimits.for_params(params, "-40:40")
    commands = displacements_for_poses(params, vectors, limits)
    drive, _ = models_of(params)
    expected, _ = model_inverse_kinematics(params, pose_to_matrix(vectors), drive)
    np.testing.assert_array_equal(commands, expected)
    # ... which differ from the geometry's by the drives (micrometres, backlash included).
    rigid = inverse_kinematics(params, pose_to_matrix(vectors))
    assert 1e-3 < np.abs(commands - rigid).max() < 0.1


def test_drift_without_repeated_homes_is_named_as_the_likely_cause():
    drift = TwinDrift(np.array([8e-3, 0.0, 0.0]), np.array([0.0, 0.0, 8e-5]))
    twin, h, m = campaign(3, drift=drift)
    result, messages = calibrated(twin, h, m, "geometric")
    adequacy = [msg for msg in messages if msg.startswith("model adequacy")]
    assert len(adequacy) == 1 and "drift" in adequacy[0] and "drive errors" not in adequacy[0]
    assert result.statistics["adequacy"]["causes"][0]["kind"] == "drift"


def test_drive_terms_of_a_motor_that_never_moves_are_named_and_then_fixed():
    rng = np.random.default_rng(3)
    twin = make_effects_twin(3, drives=random_drives(rng))
    h = np.vstack([np.zeros((1, 6)), rng.uniform(-6, 6, (40, 6))])
    h[:, 0] = 0.0                       # motor 1 stays at home: its drive is not seen
    m = twin.measure(h)
    everything, _ = calibrated(twin, h, m, "drive", select_terms=False)
    phrases = " ".join(u["phrase"] for u in everything.identifiability["unresolved"])
    for term in ("motor 1 scale", "motor 1 backlash", "motor 1 lead error sin 1x pitch"):
        assert term in phrases
    selected, messages = calibrated(twin, h, m, "drive")
    fixed = selected.statistics["model"]["fixed_at_zero"]
    assert {"motor 1 scale", "motor 1 backlash"} <= set(fixed)
