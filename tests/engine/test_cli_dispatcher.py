"""The command line's dispatcher: help lists SPEC.md section 3, errors exit as the SPEC says."""
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXTENSIONS = ["verify"]
SPEC_COMMANDS = ["planes", "frames", "calibrate", "ik", "fk", "plan", "robot", "simulate", "demo"]


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "ThreePlanesWorkbench", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


def test_help_lists_every_spec_command():
    out = run_cli("--help")
    assert out.returncode == 0
    listed = [line.split()[0] for line in out.stdout.splitlines() if line.startswith("  ")]
    # SPEC section 3's commands in its order, and ours beyond it (verify: the paper's
    # verification on a real robot's measurements, which SPEC's list has no command for).
    assert [c for c in listed if c not in EXTENSIONS] == SPEC_COMMANDS
    assert set(listed) - set(SPEC_COMMANDS) == set(EXTENSIONS)


def test_unknown_command_is_refused():
    out = run_cli("frobnicate")
    assert out.returncode == 2
    assert "unknown command 'frobnicate'" in out.stderr


def test_engine_layers_import_without_freecad():
    """The layer rule: core, formats, engine, motion, report, usecases and cli import no
    FreeCAD, Qt or Coin."""
    code = """
import pkgutil, importlib, sys
import ThreePlanesWorkbench
for layer in ("core", "formats", "engine", "motion", "report", "usecases", "cli"):
    package = importlib.import_module("ThreePlanesWorkbench." + layer)
    for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
        importlib.import_module(info.name)
bad = sorted(m for m in sys.modules
             if m.split(".")[0] in ("FreeCAD", "FreeCADGui", "Part", "PySide", "PySide2", "pivy")
             or m.startswith(("ThreePlanesWorkbench.document", "ThreePlanesWorkbench.gui")))
print(bad)
sys.exit(1 if bad else 0)
"""
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
