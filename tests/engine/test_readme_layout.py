"""The README's "How the code is laid out" against the files on disk.

The engine's stage table names every module of each stage (the first backticked
name of each comma-separated entry of its "modules" column); the layer table's rows
name modules as ``name.py`` (and a sub-package as ``name/``). A module missing from
its stage's list, or a name in a list with no file, fails here, so the table stays
what a new reader can trust. The motion row lists all of its layer's modules, so it
is checked both ways; the other layer rows name a few modules each, which must exist.
"""

import os
import re

import pytest

import ThreePlanesWorkbench
from test_import_layers import ENGINE_STAGE_RANK

PACKAGE_DIR = os.path.dirname(os.path.abspath(ThreePlanesWorkbench.__file__))
README = os.path.join(os.path.dirname(PACKAGE_DIR), "README.md")

#: Layer rows that list every module of their layer (the others name a few).
COMPLETE_LAYER_ROWS = ("motion",)


def layout_section(text):
    """The text of the README's "How the code is laid out" section."""
    start = text.index("## How the code is laid out")
    end = text.find("\n## ", start + 1)
    return text[start:end if end >= 0 else len(text)]


def table_rows(section, header):
    """The cells of each row of the table whose header row starts with ``header``."""
    lines = section.splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith(header))
    rows = []
    for line in lines[first + 2:]:                 # past the header and its --- line
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip().strip("|").split(" | ")])
    return rows


def top_level_entries(cell):
    """``cell`` split at its commas outside parentheses."""
    entries, depth, current = [], 0, ""
    for char in cell:
        depth += {"(": 1, ")": -1}.get(char, 0)
        if char == "," and depth == 0:
            entries.append(current)
            current = ""
        else:
            current += char
    return entries + [current]


def stage_table(text):
    """``{stage: (number, [module names])}`` of the README's engine stage table."""
    stages = {}
    for number, stage, _, modules in table_rows(layout_section(text), "| # | stage |"):
        name = re.fullmatch(r"`engine/(\w+)`", stage).group(1)
        listed = [re.match(r"\s*`(\w+)`", entry) for entry in top_level_entries(modules)]
        assert all(listed), f"README stage {name}: an entry that is not a `module`: {modules}"
        stages[name] = (int(number), [m.group(1) for m in listed])
    return stages


def layer_rows(text):
    """``{layer: set of the names ending in .py or / in its row}`` of the layer table."""
    rows = {}
    for cells in table_rows(layout_section(text), "| layer |"):
        for layer in re.findall(r"`(\w+)`", cells[0]):
            rows[layer] = set(re.findall(r"`([\w/]+?\.py|\w+/)`", cells[1]))
    return rows


def modules_on_disk(folder):
    """The modules (file names without ``.py``) of ``folder``, ``__init__`` left out."""
    return {name[:-3] for name in os.listdir(folder)
            if name.endswith(".py") and name != "__init__.py"}


def layer_names_on_disk(layer):
    """What a complete row of ``layer`` names: each module's file name, each
    sub-package as ``name/`` and its modules' file names."""
    names = set()
    for folder, subfolders, files in os.walk(os.path.join(PACKAGE_DIR, layer)):
        subfolders[:] = [s for s in subfolders if s != "__pycache__"]
        if folder != os.path.join(PACKAGE_DIR, layer):
            names.add(os.path.basename(folder) + "/")
        names |= {f for f in files if f.endswith(".py") and f != "__init__.py"}
    return names


def stage_differences(text, stage):
    """``(not in the table, in the table with no file, listed twice)`` for ``stage``."""
    _, listed = stage_table(text)[stage]
    on_disk = modules_on_disk(os.path.join(PACKAGE_DIR, "engine", stage))
    twice = sorted({name for name in listed if listed.count(name) > 1})
    return sorted(on_disk - set(listed)), sorted(set(listed) - on_disk), twice


def layer_differences(text):
    """``{layer: (not in a complete row, in the row with no file)}`` where either is not
    empty; only :data:`COMPLETE_LAYER_ROWS` can miss a module."""
    out = {}
    for layer, listed in layer_rows(text).items():
        on_disk = layer_names_on_disk(layer)
        missing = sorted(on_disk - listed) if layer in COMPLETE_LAYER_ROWS else []
        if missing or listed - on_disk:
            out[layer] = (missing, sorted(listed - on_disk))
    return out


def read_readme():
    with open(README, encoding="utf-8") as handle:
        return handle.read()


def test_the_stage_table_names_every_stage_in_its_order():
    stages = stage_table(read_readme())
    on_disk = {name for name in os.listdir(os.path.join(PACKAGE_DIR, "engine"))
               if os.path.isfile(os.path.join(PACKAGE_DIR, "engine", name, "__init__.py"))}
    assert set(stages) == on_disk
    assert {name: number for name, (number, _) in stages.items()} == \
        {name: rank + 1 for name, rank in ENGINE_STAGE_RANK.items()}


@pytest.mark.parametrize("stage", sorted(ENGINE_STAGE_RANK))
def test_the_stage_table_lists_exactly_the_modules_of_the_stage(stage):
    assert stage_differences(read_readme(), stage) == ([], [], [])


def test_the_layer_rows_name_their_modules():
    assert set(COMPLETE_LAYER_ROWS) <= set(layer_rows(read_readme()))
    assert layer_differences(read_readme()) == {}


def test_the_checks_find_a_missing_a_stray_and_a_twice_listed_module():
    text = read_readme()
    row = next(line for line in text.splitlines() if line.startswith("| 5 | `engine/calibrate`"))
    name = stage_table(text)["calibrate"][1][0]
    renamed = text.replace(row, row.replace(f"`{name}`", f"`{name}_gone`"))
    assert stage_differences(renamed, "calibrate") == ([name], [f"{name}_gone"], [])
    twice = text.replace(row, row[:row.rindex(" |")] + f", `{name}` |")
    assert stage_differences(twice, "calibrate") == ([], [], [name])
    motion = next(line for line in text.splitlines() if line.startswith("| `motion` |"))
    for listed in (re.search(r"`(\w+)\.py`", motion).group(1) + ".py",
                   re.search(r"`(\w+/)`", motion).group(1)):
        renamed = text.replace(motion, motion.replace(f"`{listed}`", "`gone.py`"))
        assert layer_differences(renamed) == {"motion": ([listed], ["gone.py"])}
