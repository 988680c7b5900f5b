"""The RMS of the six pose components in words (usecases/pose_rms_words.py)."""

import numpy as np

from ThreePlanesWorkbench.usecases.pose_rms_words import pose_rms_change_words, pose_rms_words


def test_six_rms_in_order_read_um_then_arc_minutes():
    rms = np.array([1.234, 0.5, 2.0, 0.1234, 0.01, 1.5])
    assert pose_rms_words(rms) == "x 1.23, y 0.5, z 2 um; phi 0.123, theta 0.01, psi 1.5 '"
    assert pose_rms_words(rms, position_format=".2f", angle_format=".3f") == (
        "x 1.23, y 0.50, z 2.00 um; phi 0.123, theta 0.010, psi 1.500 '")


def test_a_mapping_leaves_missing_components_out_and_the_angle_unit_is_as_asked():
    rms = {"psi": 0.089, "x": 1.84, "z": 0.774, "phi": 0.0738}
    assert pose_rms_words(rms, angle_unit="arcmin") == (
        "x 1.84, z 0.774 um; phi 0.0738, psi 0.089 arcmin")


def test_before_and_after_per_component_with_its_unit():
    before, after = [12.34, 10, 8, 0.5, 0.6, 0.7], [1.2, 1, 0.8, 0.05, 0.06, 0.0712]
    assert pose_rms_change_words(before, after) == (
        "x 12.3 -> 1.2 um, y 10 -> 1 um, z 8 -> 0.8 um, phi 0.5 -> 0.05 ', "
        "theta 0.6 -> 0.06 ', psi 0.7 -> 0.0712 '")
