"""Paths of the workbench's icons (resources/icons/*.svg), for commands, panels and views."""

from ThreePlanesWorkbench import resource_path


def icon(name):
    """Absolute path of ``resources/icons/<name>.svg``."""
    return resource_path("icons", f"{name}.svg")
