"""The GUI's hook that gives the workbench's objects their view providers.

The document layer never imports the GUI (imports point down the layers). The
GUI layer registers one function here when FreeCAD's GUI starts
(``InitGui.py`` -> :func:`ThreePlanesWorkbench.gui.view_hook.install`); the
make-functions call :func:`attach` for each object they create, and the
proxies call it for objects restored from a file saved without a GUI. With no
GUI, or no hook registered, objects keep FreeCAD's default view provider.
"""

import FreeCAD

_hook = None


def register(attach_function):
    """Make ``attach_function(obj)`` the one that gives ``obj`` its view provider."""
    global _hook
    _hook = attach_function


def attach(obj):
    """Give ``obj`` its view provider when a GUI runs and has registered the hook."""
    if _hook is not None and FreeCAD.GuiUp and getattr(obj, "ViewObject", None) is not None:
        _hook(obj)
