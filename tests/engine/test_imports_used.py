"""Every name a module of the package imports is used in it (or listed in its ``__all__``).

A split that moves code out of a module easily leaves its imports behind; an unused
import then still ties the module to a layer it no longer needs, and the import graph
(``test_import_layers``) sees an edge that is not there.
"""

import ast
import os

import ThreePlanesWorkbench

PACKAGE_DIR = os.path.dirname(os.path.abspath(ThreePlanesWorkbench.__file__))


def unused_imports(source):
    """``[(line, name)]`` of the names ``source`` imports and never names again."""
    tree = ast.parse(source)
    bound = {}
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            for alias in node.names:
                if alias.name != "*":
                    bound.setdefault((alias.asname or alias.name).split(".")[0], node.lineno)
    named = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    exported = set()
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets):
            exported |= {e.value for e in node.value.elts if isinstance(e, ast.Constant)}
    return sorted((line, name) for name, line in bound.items()
                  if name not in named and name not in exported)


def test_the_finder_sees_unused_and_used_names():
    source = ("import os\nimport numpy as np\nfrom . import kept, gone\n"
              "__all__ = ['kept']\n"
              "def f():\n    import json\n    return np.pi, os.sep\n")
    assert unused_imports(source) == [(3, "gone"), (6, "json")]


def test_no_module_imports_a_name_it_does_not_use():
    found = []
    for folder, _, files in os.walk(PACKAGE_DIR):
        for name in sorted(files):
            if name.endswith(".py"):
                path = os.path.join(folder, name)
                with open(path, encoding="utf-8") as f:
                    found += [f"{os.path.relpath(path, PACKAGE_DIR)}:{line}: {imported}"
                              for line, imported in unused_imports(f.read())]
    assert not found, "imported and never used:\n" + "\n".join(found)
