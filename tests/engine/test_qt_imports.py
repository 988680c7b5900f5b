"""Qt only through FreeCAD's ``PySide`` module: FreeCAD maps it to the binding it was
built with (PySide2 on Qt 5 for FreeCAD 0.20 and 1.0, PySide6 for a FreeCAD built on
Qt 6), so the product runs on either without change. A direct import of a binding or
of shiboken, by statement or by name (importlib, __import__), fails this test, but for
shiboken in gui/forms.py: FreeCAD's PySide has no shiboken of its own, and find_widget
needs the binding's ``invalidate`` to drop a stale wrapper; it takes shiboken2 on Qt 5 and
shiboken6 on Qt 6, the binding FreeCAD's PySide maps to on each."""
import ast
import os

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BINDINGS = {"PySide2", "PySide6", "shiboken", "shiboken2", "shiboken6", "PyQt5", "PyQt6"}
#: The one module allowed a binding's runtime, and which: (line-free) module names.
ALLOWED = {os.path.join("ThreePlanesWorkbench", "gui", "forms.py"): {"shiboken2", "shiboken6"}}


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
        found = direct_qt_imports(f.read(), path)
    allowed = ALLOWED.get(os.path.relpath(path, ROOT), set())
    assert [(line, name) for line, name in found if name not in allowed] == []


def test_forms_takes_the_shiboken_of_the_binding_freecad_maps_to():
    """gui/forms.py's shiboken import is keyed on Qt's major version (PySide2 is Qt 5,
    PySide6 Qt 6), so it loads the runtime of the binding that is loaded."""
    path = os.path.join(ROOT, *next(iter(ALLOWED)).split(os.sep))
    with open(path, encoding="utf-8") as f:
        source = f.read()
    tree = ast.parse(source)
    chosen = [node for node in ast.walk(tree) if isinstance(node, ast.If)
              and "qVersion" in ast.unparse(node.test)]
    assert len(chosen) == 1
    body = {alias.name for node in chosen[0].body if isinstance(node, ast.Import)
            for alias in node.names}
    orelse = {alias.name for node in chosen[0].orelse if isinstance(node, ast.Import)
              for alias in node.names}
    assert ('"5."' in ast.unparse(chosen[0].test) or "'5.'" in ast.unparse(chosen[0].test))
    assert (body, orelse) == ({"shiboken2"}, {"shiboken6"})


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
