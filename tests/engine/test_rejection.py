"""The full method's outlier threshold grows with the number of points.

A fixed 4-sigma rule drops genuine points of a large campaign: 24,012 points (2,001
poses of 12) expect 24,012 x P(|z| > 4) = 1.52 false rejections, and the twin of
seed 1 lost 4 points so. The threshold is Chauvenet's with a Bonferroni bound:
m P(|z| > t) = 0.01, never below 4. Stated figure: on clean Gaussian data the
expected number of genuine points rejected stays at or below 0.01 per calibration,
whatever the number of points m.
"""

import re

import numpy as np
import pytest
from scipy.special import ndtr

from cli_runner import run_cli
from ThreePlanesWorkbench.engine.identify.rejection import (FALSE_REJECTIONS, REJECT_SIGMA,
                                                            rejection_threshold)


def expected_false_rejections(m, t):
    """m x P(|z| > t), z standard normal."""
    return m * 2.0 * ndtr(-t)


@pytest.mark.parametrize("m", [60, 158, 252, 2_412, 24_012, 240_012, 1_300_000])
def test_expected_false_rejections_stay_below_the_stated_figure(m):
    t = rejection_threshold(m)
    assert t >= REJECT_SIGMA
    assert expected_false_rejections(m, t) <= FALSE_REJECTIONS * (1 + 1e-9)
    if t > REJECT_SIGMA:  # the bound is met exactly, not more strictly than needed
        assert expected_false_rejections(m, t) == pytest.approx(FALSE_REJECTIONS, rel=1e-6)


def test_the_fixed_rule_would_not():
    # The case that showed it: 2,001 poses of 12 points under the fixed 4-sigma rule.
    assert expected_false_rejections(24_012, 4.0) == pytest.approx(1.52, abs=0.01)
    # ... and the threshold used instead still catches a 10 um mis-touch at 1 um noise.
    assert rejection_threshold(24_012) == pytest.approx(5.06, abs=0.01)
    assert rejection_threshold(1_300_000) < 6.0


def test_monte_carlo_with_the_robust_scale():
    """The bound holds with the fit's own scale (1.4826 x median |z|), not only a known one.

    600 clean sets of 24,012 standard normal residuals: 0.01 expected per set, 6 in
    all (Poisson: more than 18 has probability 2e-5); the fixed rule gives ~912.
    """
    rng = np.random.default_rng(19)
    m = 24_012
    t = rejection_threshold(m)
    rejected = fixed = 0
    for _ in range(600):
        z = rng.standard_normal(m)
        robust = 1.4826 * np.median(np.abs(z))
        rejected += int(np.count_nonzero(np.abs(z) > t * robust))
        fixed += int(np.count_nonzero(np.abs(z) > 4.0 * robust))
    assert rejected <= 18, rejected
    assert 800 < fixed < 1030, fixed


@pytest.mark.slow
def test_two_thousand_clean_poses_lose_no_point_and_mis_touches_are_still_caught(tmp_path):
    for outliers in (0, 5):
        out = tmp_path / f"twin_{outliers}"
        done = run_cli("simulate", "--out", out, "--poses", "2000", "--seed", "1",
                       "--outliers", outliers, "--outlier-um", "10")
        assert done.returncode == 0, done.stderr
        done = run_cli("calibrate", "--points", out / "points.csv", "--motors",
                       out / "motors.csv", "--nominal", out / "nominal.json",
                       "--out", out / "r.json")
        assert done.returncode == 0, done.stderr
        left_out = int(re.search(r"(\d+) point\(s\) left out", done.stdout)[1])
        # Seed 1 lost 4 genuine points under the fixed 4-sigma rule.
        assert left_out == outliers, done.stdout + done.stderr
