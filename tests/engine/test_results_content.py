"""The results view's content: Table I with units and identified - nominal, Table II, and the
identifiability report in words with the poses that would help (engine/plan/pose_advice.py).

The twins' poses here leave out a known motion: poses that only translate cannot see a
link's two ends shifting together (rank 39 of 57, the 18 missing are 3 per link), so any
turn of the platform helps and no translation does; poses that translate and turn only
about Z lack the tilts, so a tilt about X or Y makes the rank full and nothing else does;
and a full-rank set without tilts about X is helped most by a tilt about X.
"""
import numpy as np
import pytest

from ThreePlanesWorkbench.engine.measure.rotations import pose_to_matrix
from ThreePlanesWorkbench.engine.plan import design_jacobian
from ThreePlanesWorkbench.engine.plan.pose_advice import advise_poses, single_motion_poses
from ThreePlanesWorkbench.engine.robot import kinematics
from ThreePlanesWorkbench.engine.simulate.twin import make_twin
from ThreePlanesWorkbench.report import tables
from ThreePlanesWorkbench.report.tables import LINK_PARAMETER_NAMES
from ThreePlanesWorkbench.usecases import results_content as rc


@pytest.fixture(scope="module")
def twin():
    return make_twin(seed=3)


def displacements(params, poses):
    return kinematics.inverse_kinematics(params, pose_to_matrix(np.asarray(poses, float)))


def random_poses(seed, k, zero_columns=()):
    poses = np.random.default_rng(seed).uniform(-1, 1, (k, 6)) * [8, 8, 8, 4, 4, 4]
    poses[:, list(zero_columns)] = 0.0
    return poses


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


def test_translations_and_turns_about_z_lack_the_tilts(twin):
    params = twin.truth
    h = displacements(params, random_poses(2, 12, zero_columns=(4, 5)))
    advice = advise_poses(params, h)
    assert advice.rank_before < 57
    full = [c for c in advice.candidates if c.rank_after == 57]
    assert full and {(c.kind, c.axis) for c in full} <= {("rotation", "X"), ("rotation", "Y")}
    assert advice.best in full and advice.best.smallest_after > 0
    words = rc.advice_paragraphs(advice)[0]
    assert f"a {advice.best.words} from home" in words
    assert "then every unknown is determined" in words


def test_hardly_tilted_poses_are_helped_most_by_a_tilt(twin):
    # Full rank, but the poses tilt about X and Y by 0.05 deg at most (they translate and
    # turn about Z fully): the weakest combinations need a tilt, which a translation or a
    # turn about Z hardly gives.
    params = twin.truth
    poses = np.random.default_rng(0).uniform(-1, 1, (12, 6)) * [8, 8, 8, 4, 0.05, 0.05]
    h = displacements(params, poses)
    advice = advise_poses(params, h)
    assert advice.rank_before == 57 and advice.smallest_before > 0
    smallest = [c.smallest_after for c in advice.candidates]
    assert smallest == sorted(smallest, reverse=True)
    tilts = advice.candidates[:4]
    assert {(c.kind, c.axis) for c in tilts} == {("rotation", "X"), ("rotation", "Y")}
    others = advice.candidates[4:]
    assert advice.best.smallest_after > 2.5 * advice.smallest_before
    assert max(c.smallest_after for c in others) < advice.best.smallest_after / 1.5
    # Independently: the smallest singular value of the column-scaled Jacobian with the
    # pose added, the columns scaled as the advice does (measured and every candidate).
    J0 = design_jacobian.model_jacobian(params, h)[0].reshape(-1, 57)
    Jc = design_jacobian.model_jacobian(params, displacements(params, [c.pose for c in
                                                                        advice.candidates]))[0]
    scale = np.sqrt((J0 ** 2).sum(0) + (Jc ** 2).sum((0, 1)))
    s = np.linalg.svd(np.vstack([J0, Jc[0]]) / scale, compute_uv=False)
    assert s[-1] == pytest.approx(advice.best.smallest_after, rel=1e-9)
    words = rc.advice_paragraphs(advice)[0]
    assert f"a {advice.best.words} from home: makes the worst determined combination" in words
    assert "Turning the platform (about X, Y) is what these poses lack" in words


def test_the_report_in_words_names_what_is_missing_and_what_helps(twin):
    params = twin.truth
    h = displacements(params, random_poses(1, 12, zero_columns=(3, 4, 5)))
    data = design_jacobian.design_report(params, h).to_dict()
    text = "\n\n".join(rc.identifiability_paragraphs(data, advise_poses(params, h), 12))
    assert "These 12 poses leave 18 of the 57 unknowns undetermined" in text
    assert "At least 3 more poses are needed" in text
    assert "its platform joint and its carriage joint shifted together along" in text
    assert "unless the platform turns" in text
    assert "Turning the platform (about X, Y, Z) is what these poses lack" in text
    assert "tilt about" in text and "translation along" not in text
    # No jargon: the words of the full method's internals stay out.
    for jargon in ("rank", "singular", "Jacobian", "B_z", "P_z", "column-scaled"):
        assert jargon not in text
    # Without the poses' displacements the report says why it cannot advise.
    text = "\n".join(rc.identifiability_paragraphs(data, None, 12, "pose 3 is gone"))
    assert "cannot be worked out: pose 3 is gone" in text


def test_the_seed_methods_report_per_link():
    data = {"per_link": [{"link": k, "rank": 9 if k != 2 else 7, "free_parameters": 9,
                          "condition": 50.0 * k} for k in range(1, 7)]}
    text = "\n".join(rc.identifiability_paragraphs(data, None))
    assert "link 2: 2 combinations" in text and "At least 2 more poses" in text
    data["per_link"][1]["rank"] = 9
    text = "\n".join(rc.identifiability_paragraphs(data, None))
    assert "worst determined is link 6 (condition number 300" in text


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


def test_the_least_precise_parameters_are_named_with_their_std():
    std = np.full(60, 2e-3)
    std.reshape(6, 10)[:, 6:9] = 1e-5   # the track directions' components (unit-free)
    std[13] = 0.55     # link 2 Bx... index 13 is link 2's 4th: Bx
    std[15] = 0.04     # link 2 Bz
    std[26] = 1e-4     # link 3 uy: 0.344 arc-minutes
    text = rc.precision_paragraphs(std)[0]
    assert text.startswith("Least precisely identified (one standard deviation): "
                           "B2x (carriage joint 2 at home, X in {b}) +-0.55 mm, "
                           "B2z (carriage joint 2 at home, Z in {b}) +-40 um, ")
    assert "track 3's, +-0.344 arc-minutes" in text
    assert rc.precision_paragraphs(None) == []
    assert rc.precision_paragraphs(np.full(60, np.nan)) == []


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
