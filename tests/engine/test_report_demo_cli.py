"""The demo command refuses to pretend: a missing piece is named and the exit status is 3."""
import sys

import pytest

from ThreePlanesWorkbench.cli import demo, main


def test_demo_without_freecad_says_so_and_writes_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.delitem(sys.modules, "FreeCAD", raising=False)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if "freecad" not in p.lower()])
    monkeypatch.setattr(demo, "FREECAD_LIBS", (str(tmp_path / "no-freecad-here"),))
    monkeypatch.delenv("FREECAD_LIB", raising=False)
    out = tmp_path / "demo-output"
    assert main(["demo", "--out", str(out)]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: FreeCAD's console library was not found")
    assert "no-freecad-here" in err[0]
    assert not out.exists()


def test_a_missing_module_is_named():
    with pytest.raises(demo.MissingPiece) as info:
        demo._require("engine.no_such_piece")
    assert str(info.value) == ("the demo needs ThreePlanesWorkbench.engine.no_such_piece, "
                               "which is not built yet")
