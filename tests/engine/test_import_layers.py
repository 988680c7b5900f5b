"""The package's import graph: no cycle, and every import points down the layer order.

The graph is built from the source with ``ast``, so it sees every import the
interpreter could run: at module level and inside functions (a function-level
import is still an import), absolute and relative. ``from P import name`` counts
as an import of module ``P.name`` when that is a module, else of ``P``.

The layer order (README "How the code is laid out"), lowest first::

    core < formats < engine < {motion, report} < usecases < document < {gui, cli}

A module may import modules of its own layer and of the layers below it, never
of a layer above nor of a sibling in braces. The engine, besides, imports no
reader or writer (``formats``) and opens no file. The package's
``__init__`` (paths and version) sits with ``core``; ``__main__`` (``python3 -m``)
above ``cli``.

Inside the engine, its stages (sub-packages) follow the data the same way, lowest
first, and every engine module sits in one::

    measure < robot < {simulate, identify, verify} < plan < calibrate
"""

import ast
import os

import pytest

import ThreePlanesWorkbench

PACKAGE = "ThreePlanesWorkbench"
PACKAGE_DIR = os.path.dirname(os.path.abspath(ThreePlanesWorkbench.__file__))

#: Layer name -> rank; equal ranks are siblings, which may not import each other.
LAYER_RANK = {"core": 0, "formats": 1, "engine": 2, "motion": 3, "report": 3, "usecases": 4,
              "document": 5, "gui": 6, "cli": 6, "__main__": 7}


#: Inside the engine: stage (sub-package of ``engine``) -> rank, as :data:`LAYER_RANK`.
ENGINE_STAGE_RANK = {"measure": 0, "robot": 1, "simulate": 2, "identify": 2, "verify": 2,
                     "plan": 3, "calibrate": 4}


def package_modules():
    """``{dotted module name: path}`` of every module of the package."""
    modules = {}
    for folder, _, files in os.walk(PACKAGE_DIR):
        for name in files:
            if not name.endswith(".py"):
                continue
            path = os.path.join(folder, name)
            rel = os.path.relpath(path, os.path.dirname(PACKAGE_DIR))[:-3]
            dotted = rel.replace(os.sep, ".")
            if dotted.endswith(".__init__"):
                dotted = dotted[:-len(".__init__")]
            modules[dotted] = path
    return modules


def imported_names(tree, module, is_package):
    """Dotted names each import statement of ``tree`` may load, with its line."""
    base = module.split(".") if is_package else module.split(".")[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parent = base[:len(base) - node.level + 1]
                target = ".".join(parent + ([node.module] if node.module else []))
            else:
                target = node.module
            yield target, node.lineno
            for alias in node.names:
                yield f"{target}.{alias.name}", node.lineno


def import_graph():
    """``{module: {imported module: first line}}`` within the package."""
    modules = package_modules()
    graph = {}
    for module, path in modules.items():
        with open(path, encoding="utf-8") as f:
            tree = ast.parse(f.read(), filename=path)
        edges = {}
        for name, line in imported_names(tree, module, path.endswith("__init__.py")):
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name and name != module:
                edges.setdefault(name, line)
        graph[module] = edges
    return graph


def layer_of(module):
    """The layer of a dotted module name: its first folder under the package."""
    parts = module.split(".")
    return "core" if len(parts) == 1 else parts[1]


def stage_of(module):
    """The engine stage of a dotted module name of the engine: its folder under
    ``engine`` (None for ``engine`` itself)."""
    parts = module.split(".")
    return parts[2] if len(parts) > 2 else None


def find_cycle(graph):
    """One import cycle as a list of modules (first repeated last), or None."""
    state = {}
    stack = []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = "done"
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


GRAPH = import_graph()


def test_the_graph_sees_function_level_and_relative_imports():
    tree = ast.parse("from . import b\nfrom ..core import errors\n"
                     "def f():\n    import ThreePlanesWorkbench.engine.robot.kinematics\n")
    names = {n for n, _ in imported_names(tree, f"{PACKAGE}.motion.a", is_package=False)}
    assert {f"{PACKAGE}.motion.b", f"{PACKAGE}.core.errors",
            f"{PACKAGE}.engine.robot.kinematics"} <= names
    # ``from package import module`` is an edge to the module itself.
    assert f"{PACKAGE}.motion.simulator" in GRAPH[f"{PACKAGE}.motion.urlhandler.protocol_tpsim"]


def test_find_cycle_finds_one():
    graph = {"a": {"b": 1}, "b": {"c": 1}, "c": {"a": 1}, "d": {"a": 1}}
    assert find_cycle(graph) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b": 1}, "b": {}}) is None


def test_every_folder_of_the_package_is_a_known_layer():
    unknown = sorted({layer_of(m) for m in GRAPH} - set(LAYER_RANK))
    assert not unknown, (f"folders without a layer: {unknown}; add them to LAYER_RANK here "
                         f"and to the README's layout section")


def test_no_import_cycle():
    cycle = find_cycle(GRAPH)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


@pytest.mark.parametrize("layer", sorted(LAYER_RANK))
def test_imports_point_down_the_layer_order(layer):
    wrong = []
    for module, edges in sorted(GRAPH.items()):
        if layer_of(module) != layer:
            continue
        for target, line in sorted(edges.items()):
            other = layer_of(target)
            if other != layer and LAYER_RANK[other] >= LAYER_RANK[layer]:
                wrong.append(f"{module} (line {line}) imports {target}")
    assert not wrong, f"{layer} imports a layer above or beside it:\n" + "\n".join(wrong)


#: What opens a file: the built-in and its aliases, and the file forms of json and numpy.
FILE_OPENERS = {"open", "io.open", "os.open", "os.fdopen", "codecs.open", "json.dump",
                "json.load", "np.load", "np.save", "np.savez", "np.loadtxt", "np.savetxt",
                "np.genfromtxt", "numpy.load", "numpy.save", "numpy.loadtxt", "numpy.savetxt"}


def file_openings(tree):
    """``(call, line)`` of each call in ``tree`` that opens a file: a name of
    :data:`FILE_OPENERS`, a method ``.open``/``.read_text``/``.write_text`` (pathlib)
    or a ``.tofile``/``.fromfile`` of numpy."""
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        name = _dotted(node.func)
        method = node.func.attr if isinstance(node.func, ast.Attribute) else None
        if name in FILE_OPENERS or method in ("open", "read_text", "write_text", "read_bytes",
                                              "write_bytes", "tofile", "fromfile"):
            yield name or f".{method}", node.lineno


def _dotted(node):
    """``a.b.c`` of a name or an attribute chain, else None."""
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = _dotted(node.value)
        return f"{base}.{node.attr}" if base else None
    return None


def test_the_file_check_finds_every_way_of_opening():
    tree = ast.parse("with open(p) as f: pass\nio.open(p)\njson.dump(d, f)\n"
                     "np.savetxt(p, a)\npathlib.Path(p).write_text('x')\n"
                     "json.dumps(d)\nnp.asarray(a)\n")
    assert sorted(line for _, line in file_openings(tree)) == [1, 2, 3, 4, 5]


def test_the_engine_opens_no_file_and_imports_no_reader():
    """The engine works on the core's types and never opens a file; the
    readers and writers (``formats``) and the jobs that use them (``usecases``) do."""
    wrong = []
    for module, path in sorted(package_modules().items()):
        if layer_of(module) != "engine":
            continue
        wrong += [f"{module} (line {line}) imports {target}"
                  for target, line in sorted(GRAPH[module].items())
                  if layer_of(target) == "formats"]
        with open(path, encoding="utf-8") as f:
            tree = ast.parse(f.read(), filename=path)
        wrong += [f"{module} (line {line}) calls {call}" for call, line in file_openings(tree)]
    assert not wrong, "the engine touches files:\n" + "\n".join(wrong)


def test_every_engine_module_sits_in_a_stage():
    loose = sorted(m for m in GRAPH if layer_of(m) == "engine" and m != f"{PACKAGE}.engine"
                   and stage_of(m) not in ENGINE_STAGE_RANK)
    assert not loose, (f"engine modules outside the stages {sorted(ENGINE_STAGE_RANK)}: "
                       f"{loose}; put them in one (README, 'How the code is laid out')")


@pytest.mark.parametrize("stage", sorted(ENGINE_STAGE_RANK))
def test_engine_imports_point_down_the_stage_order(stage):
    wrong = []
    for module, edges in sorted(GRAPH.items()):
        if layer_of(module) != "engine" or stage_of(module) != stage:
            continue
        for target, line in sorted(edges.items()):
            other = stage_of(target) if layer_of(target) == "engine" else None
            if other and other != stage and ENGINE_STAGE_RANK[other] >= ENGINE_STAGE_RANK[stage]:
                wrong.append(f"{module} (line {line}) imports {target}")
    assert not wrong, (f"engine.{stage} imports a stage above or beside it:\n"
                       + "\n".join(wrong))
