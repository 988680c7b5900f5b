"""formats.json_limits: JSON read within its nesting and integer limits.

(The refusals of hostile JSON by a command are in test_input_limits.py.)"""

from ThreePlanesWorkbench.formats import json_limits


def test_json_depth_skips_brackets_inside_strings():
    assert json_limits.json_depth('{"a": "[[[[{{", "b": [1, {"c": "\\"]"}]}') == 3
    assert (json_limits.load_json('{"links": [[1, 2], {"x": -3}]}')
            == {"links": [[1, 2], {"x": -3}]})
