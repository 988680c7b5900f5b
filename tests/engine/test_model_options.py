"""The Calibrate panel's model fields read into calibrate_model's options
(usecases/model_options.py)."""
import pytest

from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.usecases.model_options import calibration_model_options


def test_the_geometric_model_asks_for_nothing_else():
    # whatever the other fields hold, and with the paper's method too
    assert calibration_model_options("geometric", "seed", "junk", "") == {"model": "geometric"}


def test_each_term_takes_only_the_values_it_needs():
    assert calibration_model_options("drive", "full", " 5,5 ", "nonsense") == {
        "model": "drive", "screw_pitch_mm": 5.5}
    assert calibration_model_options("compliance", "full", "", "0, -1, 0") == {
        "model": "compliance", "gravity": [0.0, -1.0, 0.0]}
    assert calibration_model_options("drive,compliance", "full", "4", "0.1,-2,0") == {
        "model": "drive,compliance", "screw_pitch_mm": 4.0, "gravity": [0.1, -2.0, 0.0]}


@pytest.mark.parametrize("model, method, pitch, gravity, named", [
    ("drive", "seed", "5", "", "need the full method"),
    ("drive", "full", "", "", "Pitch ''"),
    ("drive", "full", "-2", "", "Pitch '-2'"),
    ("drive", "full", "nan", "", "Pitch 'nan'"),
    ("compliance", "full", "", "0,0,0", "Gravity '0,0,0'"),
    ("compliance", "full", "", "0,-1", "Gravity '0,-1'"),
    ("compliance", "full", "", "0,inf,0", "Gravity '0,inf,0'"),
    ("drive,compliance", "full", "5", "x,y,z", "Gravity 'x,y,z'"),
])
def test_a_value_that_cannot_be_used_is_refused_naming_its_field(model, method, pitch, gravity,
                                                                 named):
    with pytest.raises(InputError, match=named.replace("(", r"\(")):
        calibration_model_options(model, method, pitch, gravity)
