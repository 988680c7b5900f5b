"""Every name a module of the package imports is used in it (or listed in its ``__all__``),
and every import inside a function says why it is late.

A split that moves code out of a module easily leaves its imports behind; an unused
import then still ties the module to a layer it no longer needs, and the import graph
(``test_import_layers``) sees an edge that is not there.

Imports belong at the top of a module; one inside a function (a late import, to keep a
heavy library such as matplotlib or Qt off the load path) carries a comment saying
why, on its own line or on the line above. Imports written one after another form
a group, which the comment of the group's first import covers.
"""

import ast
import io
import os
import tokenize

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


def uncommented_late_imports(source):
    """``[line]`` of each import inside a function of ``source`` with no comment on its
    lines nor on the line above, and not following, line after line, an import that has one."""
    commented = {token.start[0] for token in tokenize.generate_tokens(io.StringIO(source).readline)
                 if token.type == tokenize.COMMENT}
    late = {}
    for function in ast.walk(ast.parse(source)):
        if isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(function):
                if isinstance(node, (ast.Import, ast.ImportFrom)):
                    late[node.lineno] = node.end_lineno
    said = {}
    for first in sorted(late):
        own = any(line in commented for line in range(first - 1, late[first] + 1))
        # The previous import of the group, when this one starts on the line after it.
        previous = next((f for f, last in late.items() if last == first - 1), None)
        said[first] = own or (previous is not None and said[previous])
    return sorted(line for line, ok in said.items() if not ok)


def test_the_late_import_finder_wants_a_comment():
    source = ("import os\n"
              "def f():\n    import json\n"
              "def g():\n    # late: matplotlib is slow to load\n"
              "    import matplotlib\n    import matplotlib.pyplot\n"
              "    x = 1\n    import numpy\n"
              "def h():\n    from a import (b,\n                   c)  # late: a is heavy\n"
              "    import csv  # late: see above\n")
    assert uncommented_late_imports(source) == [3, 9]


def package_sources():
    """``(path relative to the package, source)`` of every module of the package."""
    for folder, _, files in os.walk(PACKAGE_DIR):
        for name in sorted(files):
            if name.endswith(".py"):
                path = os.path.join(folder, name)
                with open(path, encoding="utf-8") as f:
                    yield os.path.relpath(path, PACKAGE_DIR), f.read()


def test_every_late_import_says_why():
    found = [f"{path}:{line}" for path, source in package_sources()
             for line in uncommented_late_imports(source)]
    assert not found, ("an import inside a function without a comment saying why it is "
                       "late (on its line or the line above):\n" + "\n".join(found))


def test_no_module_imports_a_name_it_does_not_use():
    found = [f"{path}:{line}: {imported}" for path, source in package_sources()
             for line, imported in unused_imports(source)]
    assert not found, "imported and never used:\n" + "\n".join(found)
