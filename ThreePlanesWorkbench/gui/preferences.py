"""The workbench's preferences: where they are stored, their defaults, and typed access.

The page ``resources/ui/preferences.ui`` edits them (FreeCAD's ``Gui::Pref*``
widgets store each value under ``prefPath``/``prefEntry`` by themselves); the
panels read them through :func:`get`. Combo boxes store their index.
"""

import FreeCAD
import FreeCADGui

from ThreePlanesWorkbench import resource_path
from ThreePlanesWorkbench.core.units import ARCMIN_PER_DEG, UM_PER_MM
from ThreePlanesWorkbench.engine.plan import planning, workspace
from ThreePlanesWorkbench.motion.dialects import DIALECTS

PARAM_PATH = "User parameter:BaseApp/Preferences/Mod/ThreePlanes"
PAGE_UI = resource_path("ui", "preferences.ui")
PAGE_GROUP = "ThreePlanes"

#: key -> default; the type of the default is the type stored (same defaults as the .ui).
DEFAULTS = {
    "LengthUnit": 0,        # 0 micrometres, 1 millimetres
    "AngleUnit": 0,         # 0 arc-minutes, 1 degrees
    "TriadSize": 20.0,      # mm
    "Exaggeration": 100.0,  # measured frames drawn at nominal + factor x deviation
    "MarkerSize": 7,        # px (Coin markers exist in 5, 7 and 9)
    "SerialPort": "",       # empty: the simulator
    "BaudRate": 115200,
    "Dialect": 0,           # 0 grbl, 1 gcs
    "AxisLetters": "XYZABC",
    "Feed": 500.0,          # mm/min
    "PlaneMap": "",         # alpha=LABEL,beta=LABEL,gamma=LABEL
    "ImportFolder": "",
    "ImportUnits": 0,       # index in IMPORT_UNITS: files that do not declare their units
    # The robot panel's pose planner (the panel stores what it last planned with):
    "PlanTranslation": float(workspace.DEFAULT_TRANSLATION),    # mm, x, y, z each within +-
    "PlanRotation": float(workspace.DEFAULT_ROTATION),          # deg, phi, theta, psi each
    "PlanMaxCondition": float(workspace.DEFAULT_MAX_CONDITION),  # singularity margin
    "PlanCriterion": planning.CRITERIA.index(planning.DEFAULT_CRITERION),  # index in CRITERIA
}
DISPLAY_LENGTH_UNITS = (("um", UM_PER_MM), ("mm", 1.0))    # name, factor from mm
DISPLAY_ANGLE_UNITS = (("'", ARCMIN_PER_DEG), ("deg", 1.0))  # name, factor from degrees
#: The import's units option (key given to formats.load.read_points, text, tooltip), in the
#: order of the preference's index; "" is units=None: mm unless the file declares its units.
IMPORT_UNITS = (("", "file, else mm",
                 "A file that declares its units is read in them, one that does not in mm"),
                ("mm", "mm", "Files that do not declare their units are in mm; a file "
                             "declaring other units is refused"),
                ("inch", "inch", "Files that do not declare their units are in inches; a file "
                                 "declaring other units is refused"))


def _group():
    return FreeCAD.ParamGet(PARAM_PATH)


def get(key):
    """The stored value of ``key``, or its default."""
    default = DEFAULTS[key]
    group = _group()
    if isinstance(default, bool):
        return group.GetBool(key, default)
    if isinstance(default, int):
        return group.GetInt(key, default)
    if isinstance(default, float):
        return group.GetFloat(key, default)
    return group.GetString(key, default)


def put(key, value):
    """Store ``value`` under ``key`` with the type of its default."""
    default = DEFAULTS[key]
    group = _group()
    if isinstance(default, bool):
        group.SetBool(key, bool(value))
    elif isinstance(default, int):
        group.SetInt(key, int(value))
    elif isinstance(default, float):
        group.SetFloat(key, float(value))
    else:
        group.SetString(key, str(value))


def length_unit():
    """(name, factor) of the length unit shown: value_shown = value_mm * factor."""
    return DISPLAY_LENGTH_UNITS[min(max(get("LengthUnit"), 0), len(DISPLAY_LENGTH_UNITS) - 1)]


def angle_unit():
    """(name, factor) of the angle unit shown: value_shown = value_deg * factor."""
    return DISPLAY_ANGLE_UNITS[min(max(get("AngleUnit"), 0), len(DISPLAY_ANGLE_UNITS) - 1)]


def angle_unit_in_words():
    """:func:`angle_unit` with the arc-minute written out ("arcmin" for "'"), for sentences
    and table cells where a lone apostrophe reads as a typo."""
    name, factor = angle_unit()
    return ("arcmin" if name == "'" else name), factor


def import_units_index():
    """Index in :data:`IMPORT_UNITS` of the import's default units option."""
    return min(max(get("ImportUnits"), 0), len(IMPORT_UNITS) - 1)


def dialect():
    return DIALECTS[min(max(get("Dialect"), 0), len(DIALECTS) - 1)]


def plan_criterion():
    """The planner's criterion stored: one of :data:`planning.CRITERIA` ("I", "D")."""
    return planning.CRITERIA[min(max(get("PlanCriterion"), 0), len(planning.CRITERIA) - 1)]


def register_page():
    """Add the page to Edit > Preferences (called once from the workbench)."""
    # The dialog shows the group's icon, looked up by name as preferences-<group>.svg.
    FreeCADGui.addIconPath(resource_path("icons"))
    FreeCADGui.addPreferencePage(PAGE_UI, PAGE_GROUP)
