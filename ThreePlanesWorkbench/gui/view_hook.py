"""Registers with the document layer how objects get their view providers (see
:mod:`ThreePlanesWorkbench.document.view_hook`); ``InitGui.py`` calls :func:`install`."""

from ThreePlanesWorkbench.document import view_hook


def attach(obj):
    """Give a ThreePlanes object its view provider (:func:`view_providers.attach`)."""
    # Late on purpose: InitGui installs the hook at every FreeCAD start, and the view
    # providers load Coin, numpy and the overlays, needed only once an object exists.
    from ThreePlanesWorkbench.gui import view_providers
    view_providers.attach(obj)


def install():
    view_hook.register(attach)
