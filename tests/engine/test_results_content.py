"""The results view's content: Table I with units and identified - nominal, Table II, and the
poses that would help (engine/plan/pose_advice.py); the report's words are tested in
test_identifiability_words.py.

The twins' poses here leave out a known motion: poses that only translate cannot see a
link's two ends shifting together (rank 39 of 57, the 18 missing are 3 per link), so any
turn of the platform helps and no translation does.
"""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.plan import design_jacobian
from ThreePlanesWorkbench.engine.plan.pose_advice import advise_poses, single_motion_poses
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.report import tables
from ThreePlanesWorkbench.report.tables import LINK_PARAMETER_NAMES
from ThreePlanesWorkbench.usecases import results_content as rc
from twin_poses import displacements, random_poses


@pytest.fixture(scope="module")
def twin():
    return make_twin(seed=3)


def test_single_motions_are_the_twelve_axis_moves_in_words():
    poses, words, kinds, axes = single_motion_poses(8.0, 4.0)
    assert poses.shape == (12, 6)
    assert np.all(np.count_nonzero(poses, axis=1) == 1)
    assert words[0] == "translation along X by +8 mm"
    # psi (column 5) turns about X, phi (column 3) about Z: R = Rz(phi) Ry(theta) Rx(psi)
    tilt_x = words.index("tilt about X by +4 deg")
    assert poses[tilt_x][5] == 4.0 and kinds[tilt_x] == "rotation" and axes[tilt_x] == "X"
    assert poses[words.index("rotation about Z by -4 deg")][3] == -4.0


def test_translations_only_any_turn_helps_and_no_translation_does(twin):
    params = twin.truth
    h = displacements(params, random_poses(1, 12, zero_columns=(3, 4, 5)))
    advice = advise_poses(params, h)
    assert (advice.rank_before, advice.unknowns) == (39, 57)
    by_kind = {}
    for c in advice.candidates:
        by_kind.setdefault(c.kind, []).append(c)
    assert len(by_kind["rotation"]) == 6 and len(by_kind["translation"]) == 6
    # A turn adds its six equations, a translation none: ranked first, all rotations.
    assert all(c.rank_after == 45 for c in by_kind["rotation"])
    assert all(c.rank_after == 39 for c in by_kind["translation"])
    assert {c.kind for c in advice.candidates[:6]} == {"rotation"}
    # The same rank from the design analysis with the best pose really added (independent
    # of the advice's scaling and ordering).
    best = advice.best
    added = np.vstack([h, displacements(params, best.pose[None, :])])
    assert design_jacobian.design_report(params, added).rank == best.rank_after


def test_table_one_has_units_and_identified_minus_nominal(twin):
    nominal, identified = twin.nominal, twin.truth
    std = np.linspace(1e-4, 6e-3, 60)
    cells = rc.table_one_view_cells(nominal, identified, std)
    assert cells[0] == ["parameter", "what it is", "unit", "nominal", "identified",
                        "identified - nominal", "std"]
    assert len(cells) == 61
    nv, iv = nominal.to_vector(), identified.to_vector()
    for k, row in enumerate(cells[1:]):
        name = LINK_PARAMETER_NAMES[k % 10]
        link = k // 10 + 1
        assert row[0] == f"{name[0]}{link}{name[1:]}"
        assert row[2] == ("1" if name.startswith("u") else "mm")
        decimals = 6 if name.startswith("u") else 4
        assert float(row[3]) == pytest.approx(nv[k], abs=0.6 * 10 ** -decimals)
        assert float(row[4]) == pytest.approx(iv[k], abs=0.6 * 10 ** -decimals)
        fine = 6 if name.startswith("u") else 5
        assert float(row[5]) == pytest.approx(iv[k] - nv[k], abs=0.6 * 10 ** -fine)
        assert row[5][0] in "+-"
        assert float(row[6]) == pytest.approx(std[k], abs=0.6 * 10 ** -fine)
    assert cells[10][1] == "length of link 1"
    assert cells[4][1] == "carriage joint 1 at home, X in {b}"
    # the twin's joints are off by about 1 mm: the difference column shows it
    assert max(abs(float(r[5])) for r in cells[1:] if r[2] == "mm") > 0.5


def test_table_two_and_the_summary_in_the_units_asked_for():
    before = np.zeros((2, 6))
    before[:, 0] = [30.0, -40.0]   # um: RMS sqrt(1250)
    before[:, 3] = [1.2, -1.2]     # arc-minutes: RMS 1.2
    after = before / 10
    cells = rc.table_two_view_cells(before, after, in_sample=False,
                                    length_unit=("mm", 1.0), angle_unit=("deg", 1.0))
    assert cells[0] == ["pose variable", "unit", "pre-calibration", "post-calibration",
                        "post - pre"]
    assert cells[1] == ["x", "mm", f"{np.sqrt(1250) / 1000:.4f}", f"{np.sqrt(12.5) / 1000:.4f}",
                        f"{(np.sqrt(12.5) - np.sqrt(1250)) / 1000:+.4f}"]
    assert cells[4][:4] == ["phi", "deg", "0.0200", "0.0020"]
    text = tables.worst_rms_text(before, after, "calibration poses")
    assert text == ("Worst RMS over the calibration poses: position 35.36 -> 3.536 um, "
                    "angle 1.2 -> 0.12 arcmin (nominal -> identified).")


def test_table_one_lists_the_drive_and_compliance_terms_in_their_units(twin):
    # statistics["model"] as engine.identify.models.term_results writes it.
    summary = {"drive": {"pitch_mm": 5.0, "scale_ppm": [100.0 * k for k in range(6)],
                         "scale_std_ppm": [2.0] * 6,
                         "lead_sin_um": [[1.5]] * 6, "lead_sin_std_um": [[0.1]] * 6,
                         "lead_cos_um": [[-0.5]] * 6, "lead_cos_std_um": [[0.1]] * 6,
                         "backlash_um": [3.0] * 6, "backlash_std_um": [0.2] * 6},
               "compliance": {"kappa_um": [4.0] * 6, "kappa_std_um": [0.5] * 6,
                              "centre_of_mass_mm": [1.0, 2.0, 30.0],
                              "centre_of_mass_std_mm": [0.1, 0.1, 0.3]}}
    rows = rc.model_term_cells(summary)
    assert len(rows) == 6 * 4 + 6 + 3
    by_symbol = {r[0]: r for r in rows}
    assert by_symbol["scale3"] == ["scale3", "motor 3 scale error", "ppm", "0.000", "200.000",
                                   "+200.000", "2.000"]
    assert by_symbol["lead2sin1"][2:6] == ["um", "0.000", "1.500", "+1.500"]
    assert by_symbol["backlash6"][2] == "um" and by_symbol["kappa1"][2] == "um"
    assert by_symbol["comz"][2:] == ["mm", "", "30.000", "", "0.300"]
    assert by_symbol["lead2sin1"][1] == "motor 2 lead error, sine 1x per turn"
    summary["drive"]["scale_ppm"][0] = summary["drive"]["scale_std_ppm"][0] = 0.0
    assert rc.model_term_cells(summary)[0][6] == "fixed at 0"  # the fit left it out
    assert rc.model_term_cells(None) == [] and rc.model_term_cells({"fixed_at_zero": ["x"]}) == []


def test_a_verifications_table_two_is_of_fresh_poses(twin):
    before, after = np.full((4, 6), 20.0), np.full((4, 6), 2.0)
    content = rc.results_content("R", twin.nominal, twin.truth, None, before * 0.5, after * 0.5,
                                 range(1, 5), "calibration pose",
                                 verifications=[("Verification: 4 poses", before, after)])
    (title, note, cells), = content.verification_tables
    assert title == "Verification: 4 poses" and "not used in the fit" in note
    assert cells[0][3] == "post-calibration" and cells[1][2:4] == ["20.0000", "2.0000"]
    assert content.table_two[0][3] == "post-calibration (fit)"  # the fit's own: in-sample
    assert content.advice is None  # no motor displacements given


def test_a_calibration_of_translations_only_is_told_to_turn_the_platform(twin):
    # End to end on the twin's measured probe points: poses that only translate (for the
    # controller's nominal model; the true robot turns a little on the way), the full
    # method's own report, then the words of the results view. The fit separates every
    # unknown, but only through the robot's small deviations: hardly determined.
    from ThreePlanesWorkbench.core.diagnostics import Diagnostics
    from ThreePlanesWorkbench.engine.calibrate.model_calibration import calibrate_model
    poses = random_poses(7, 10, zero_columns=(3, 4, 5))
    h = np.vstack([np.zeros((1, 6)), twin.motors_for(poses)])
    result = calibrate_model(twin.nominal, twin.measure(h), (np.arange(len(h)), h),
                             diagnostics=Diagnostics())
    report = result.identifiability
    assert report["rank"] == 57 and report["condition"] > 1e5
    content = rc.results_content("twin", twin.nominal, result.params, result.std,
                                 np.ones((len(h), 6)), np.ones((len(h), 6)), range(len(h)),
                                 "calibration pose", report, result.statistics, h=result.h)
    advice = content.advice
    assert (advice.rank_before, advice.unknowns) == (39, 57)  # at the nominal
    assert advice.best.kind == "rotation" and advice.best.rank_after == 45
    assert all(c.rank_after == 39 for c in advice.candidates if c.kind == "translation")
    text = content.identifiability_text()
    assert "hardly determined (more than 10000 times worse than the best)" in text
    assert "At the nominal geometry these poses leave 18 combinations undetermined" in text
    assert "Turning the platform (about X, Y, Z) is what these poses lack" in text
    assert "translation along" not in text


def test_a_calibration_not_kept_yet_is_shown_in_the_units_given(twin):
    # The Calibrate panel's content: a calibration on the twin's measured probe points,
    # its fit errors, and the units the GUI's preferences give (mm and degrees here).
    from ThreePlanesWorkbench.core.diagnostics import Diagnostics
    from ThreePlanesWorkbench.engine.calibrate.model_calibration import calibrate_model
    from ThreePlanesWorkbench.usecases.calibration_pose_errors import calibration_pose_errors
    h = np.vstack([np.zeros((1, 6)), twin.motors_for(random_poses(11, 10))])
    result = calibrate_model(twin.nominal, twin.measure(h), (np.arange(len(h)), h),
                             diagnostics=Diagnostics())
    errors = calibration_pose_errors(twin.nominal, result)
    content = rc.calibration_content("Session, not kept yet", twin.nominal, result, errors,
                                     ("mm", 1.0), ("deg", 1.0), warnings=["a warning"])
    assert content.title == "Session, not kept yet" and content.warnings == ["a warning"]
    assert content.table_one[1:61] == rc.table_one_view_cells(twin.nominal, result.params,
                                                              result.std)[1:]
    before = np.asarray(errors["before"]).reshape(-1, 6)   # um and arc-minutes
    after = np.asarray(errors["after"]).reshape(-1, 6)
    x_rms = [np.sqrt(np.mean(e[:, 0] ** 2)) / 1000 for e in (before, after)]   # mm
    phi_rms = [np.sqrt(np.mean(e[:, 3] ** 2)) / 60 for e in (before, after)]   # deg
    assert content.table_two[1][:4] == ["x", "mm", f"{x_rms[0]:.4f}", f"{x_rms[1]:.4f}"]
    assert content.table_two[4][:4] == ["phi", "deg", f"{phi_rms[0]:.4f}", f"{phi_rms[1]:.4f}"]
    assert content.table_two_note == rc.IN_SAMPLE_NOTE
    assert " mm, angle " in content.summary and content.summary.endswith(
        " deg (nominal -> identified).")
    assert content.advice is not None   # the poses' displacements came with the calibration
    assert content.advice.unknowns == 57
