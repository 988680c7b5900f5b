"""The demo command refuses to pretend: without FreeCAD it says so and the exit status is 3."""
import sys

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
