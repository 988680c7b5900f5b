"""Qt only through FreeCAD's ``PySide`` module: FreeCAD maps it to the binding it was
built with (PySide2 on Qt 5 for FreeCAD 0.20 and 1.0, PySide6 for a FreeCAD built on
Qt 6), so the product runs on either without change. A direct import of a binding or
of shiboken, by statement or by name (importlib, __import__), fails this test."""
import ast
import os

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BINDINGS = {"PySide2", "PySide6", "shiboken", "shiboken2", "shiboken6", "PyQt5", "PyQt6"}


def product_files():
    """The product's Python files: the package, Init.py and InitGui.py."""
    files = [os.path.join(ROOT, name) for name in ("Init.py", "InitGui.py")]
    for path, dirs, names in os.walk(os.path.join(ROOT, "ThreePlanesWorkbench")):
        dirs[:] = [d for d in dirs if d != "__pycache__"]
        files += [os.path.join(path, n) for n in names if n.endswith(".py")]
    return sorted(f for f in files if os.path.isfile(f))


def direct_qt_imports(source, filename="<source>"):
    """(line, module) of each import of a Qt binding other than FreeCAD's PySide in
    ``source``: import statements, and string constants naming a binding (what
    importlib.import_module or __import__ would be given)."""
    found = []
    for node in ast.walk(ast.parse(source, filename)):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = [node.module or ""]
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            names = [node.value]
        else:
            continue
        found += [(node.lineno, name) for name in names if name.split(".")[0] in BINDINGS]
    return found


@pytest.mark.parametrize("path", product_files(), ids=lambda p: os.path.relpath(p, ROOT))
def test_the_product_imports_qt_only_through_freecads_pyside(path):
    with open(path, encoding="utf-8") as f:
        assert direct_qt_imports(f.read(), path) == []


def test_the_check_finds_each_way_of_importing_a_binding():
    source = ("import PySide2\n"
              "from PySide6.QtWidgets import QWidget\n"
              "import shiboken2 as sb\n"
              "import importlib\n"
              "qt = importlib.import_module('PySide6.QtCore')\n"
              "from PySide import QtCore, QtGui\n"
              "import PySide.QtGui\n")
    assert direct_qt_imports(source) == [(1, "PySide2"), (2, "PySide6.QtWidgets"),
                                         (3, "shiboken2"), (5, "PySide6.QtCore")]


def test_the_product_files_are_found():
    names = {os.path.relpath(p, ROOT) for p in product_files()}
    assert {"Init.py", "InitGui.py", os.path.join("ThreePlanesWorkbench", "__init__.py")} <= names
    assert any(n.startswith(os.path.join("ThreePlanesWorkbench", "gui")) for n in names)
