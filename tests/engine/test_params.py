"""The SPEC's robot-parameters JSON: round trip, validation, clear errors."""
import json

import numpy as np
import pytest

from ThreePlanesWorkbench.engine.robot.params import RobotParameters
from ThreePlanesWorkbench.core.diagnostics import ThreePlanesWarning
from ThreePlanesWorkbench.core.errors import InputError
from ThreePlanesWorkbench.usecases.parameter_files import read_parameters, write_parameters


def closed_params():
    rng = np.random.default_rng(3)
    P = rng.uniform(-50, 50, (6, 3))
    u = np.tile([0.0, 0.0, 1.0], (6, 1))
    B = P - np.array([0, 0, 95.0])
    return RobotParameters(P, B, u, np.full(6, 95.0), stroke=np.tile([-20.0, 20.0], (6, 1)))


def test_json_round_trip_keeps_values_and_unknown_keys(tmp_path):
    params = closed_params()
    params.extra["method"] = "full"
    path = tmp_path / "p.json"
    write_parameters(str(path), params)
    data = json.loads(path.read_text())
    assert data["schema"] == "threeplanes/robot-parameters@1" and len(data["links"]) == 6
    back = read_parameters(str(path))
    np.testing.assert_array_equal(back.to_vector(), params.to_vector())
    np.testing.assert_array_equal(back.stroke, params.stroke)
    assert back.extra["method"] == "full"


def test_vector_layout_is_ten_per_link():
    params = closed_params()
    v = params.to_vector()
    assert v.shape == (60,)
    np.testing.assert_array_equal(v[10:13], params.P[1])
    assert v[19] == params.l[1]


def write(tmp_path, data):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data) if not isinstance(data, str) else data)
    return str(path)


def test_errors_name_file_and_problem(tmp_path):
    good = closed_params().to_dict()
    bad = json.loads(json.dumps(good)); bad["links"] = bad["links"][:5]
    with pytest.raises(InputError, match="bad.json: expected 6 links, found 5"):
        read_parameters(write(tmp_path, bad))
    bad = json.loads(json.dumps(good)); bad["links"][2]["u"] = [0, 0, 2]
    with pytest.raises(InputError, match="link 3: track direction u has length 2"):
        read_parameters(write(tmp_path, bad))
    with pytest.raises(InputError, match=r"bad.json:3: not valid JSON"):
        read_parameters(write(tmp_path, '{\n"links":\n [,]}'))
    bad = json.loads(json.dumps(good)); bad["links"][0]["l"] = "95"
    with pytest.raises(InputError, match="link 1: l must be a number"):
        read_parameters(write(tmp_path, bad))


def test_home_closure_warns_then_refuses(tmp_path):
    data = closed_params().to_dict()
    data["links"][4]["l"] += 0.01
    with pytest.warns(ThreePlanesWarning, match="link 5: home closes only to -10.0 um"):
        read_parameters(write(tmp_path, data))
    data["links"][4]["l"] += 30
    with pytest.raises(InputError, match="link 5: home does not close"):
        read_parameters(write(tmp_path, data))


def test_written_files_get_ordinary_permissions(tmp_path):
    import os
    import stat
    path = tmp_path / "p.json"
    write_parameters(str(path), closed_params())
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o666 & ~umask
