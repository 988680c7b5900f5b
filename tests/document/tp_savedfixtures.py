"""What the saved-document tests share (not a test module: its name is outside tp_doc_*).

A fixture ``tests/document/data/<name>.FCStd`` is opened from a copy (the checked-in
file is never written) beside its ``<name>.json``, which holds per object the proxy's
module and class as saved and the values saved (scripts/make_document_fixture.py).
"""
import json
import os
import re
import shutil
import tempfile
import unittest

import FreeCAD
import numpy as np

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")


def json_parts(text):
    """A JSON text as (its structure with numbers blanked, its numbers as floats)."""
    numbers = []

    def walk(value):
        if isinstance(value, bool) or value is None or isinstance(value, str):
            return value
        if isinstance(value, (int, float)):
            numbers.append(float(value))
            return 0
        if isinstance(value, list):
            return [walk(v) for v in value]
        return {k: walk(v) for k, v in value.items()}
    return walk(json.loads(text)), np.array(numbers)


def as_floats(value):
    """A saved value (repr strings, nested) or a property value as a float array."""
    if isinstance(value, FreeCAD.Placement):
        return np.array(value.toMatrix().A, dtype=float)
    if isinstance(value, FreeCAD.Vector):
        return np.array(tuple(value), dtype=float)
    if isinstance(value, list) and value and isinstance(value[0], FreeCAD.Vector):
        return np.array([tuple(v) for v in value], dtype=float)
    return np.array(value, dtype=float)


def unsigned_zeros(text):
    """``text`` with "-0.000" written "0.000" (a zero rounded from either side)."""
    return re.sub(r"-(0\.0+)(?![0-9])", r"\1", text)


class SavedFixtureCase(unittest.TestCase):
    """A saved fixture opened once for the class: ``fixture`` names it (no suffix)."""

    fixture = None

    @classmethod
    def setUpClass(cls):
        with open(os.path.join(DATA, f"{cls.fixture}.json")) as f:
            cls.saved = json.load(f)
        cls.folder = tempfile.mkdtemp(prefix=f"tp-{cls.fixture}-")
        path = os.path.join(cls.folder, "fixture.FCStd")
        shutil.copy(os.path.join(DATA, f"{cls.fixture}.FCStd"), path)
        cls.doc = FreeCAD.openDocument(path)

    @classmethod
    def tearDownClass(cls):
        FreeCAD.closeDocument(cls.doc.Name)
        shutil.rmtree(cls.folder)

    def assert_values(self, name, stage):
        obj = self.doc.getObject(name)
        for prop, saved in self.saved[name]["values"].items():
            value = getattr(obj, prop)
            with self.subTest(object=name, property=prop, stage=stage):
                if prop.endswith("Json") and saved:
                    # The Robot recomputes its nominal from the CAD on opening: the
                    # same numbers to rounding (placements compose at |x| ~ 600 mm).
                    structure, numbers = json_parts(value)
                    saved_structure, saved_numbers = json_parts(saved)
                    self.assertEqual(structure, saved_structure)
                    np.testing.assert_allclose(numbers, saved_numbers, rtol=1e-12,
                                               atol=1e-9)
                elif isinstance(saved, (str, bool)):
                    self.assertEqual(value, saved)
                elif isinstance(value, list) and value and isinstance(value[0], str):
                    # Lists of text (the summaries, the files read). The Robot's nominal,
                    # recomputed from the CAD, may print a zero of the other sign.
                    self.assertEqual([unsigned_zeros(v) for v in value],
                                     [unsigned_zeros(v) for v in saved])
                elif stage == "read":  # as saved (placements are kept as quaternions)
                    np.testing.assert_allclose(as_floats(value), as_floats(saved),
                                               rtol=1e-12, atol=1e-12)
                else:  # recomputed: the same fits and frames to rounding
                    np.testing.assert_allclose(as_floats(value), as_floats(saved),
                                               rtol=1e-9, atol=1e-9)
