"""Show/hide frame overlays: hide every ThreePlanes overlay shown, and show exactly those
again at the next use, after a save and reopen too (what was shown is kept in a view
property saved with the document).
"""

from ThreePlanesWorkbench.document.calibration_sessions import threeplanes_objects

#: View property of an overlay recording, while the toggle hides the overlays, whether it
#: was shown ("shown", "hidden"; "" when the toggle has not hidden it). Saved with the
#: document: the next toggle, after a reopen too, shows exactly what was shown.
SHOWN_BEFORE_TOGGLE = "ShownBeforeToggle"


def overlay_views(doc):
    """The view objects of the document's ThreePlanes objects (each one's overlay)."""
    return [o.ViewObject for o in threeplanes_objects(doc) if o.ViewObject is not None]


def toggle_overlays(doc):
    """Hide the overlays shown, recording what was shown; or restore exactly that.

    With nothing recorded and nothing shown (each hidden by hand), every overlay is
    shown. Returns True when overlays are shown afterwards.
    """
    views = overlay_views(doc)
    recorded = {v: getattr(v, SHOWN_BEFORE_TOGGLE, "") for v in views}
    if any(recorded.values()):
        # Shown first, hidden last: showing a session (a group) shows its children too.
        for view in sorted(views, key=lambda v: recorded[v] != "shown"):
            view.Visibility = recorded[view] == "shown"
        for view in views:
            if recorded[view]:
                setattr(view, SHOWN_BEFORE_TOGGLE, "")
        return True
    if not any(v.Visibility for v in views):
        for view in views:
            view.Visibility = True
        return True
    for view in views:
        if SHOWN_BEFORE_TOGGLE not in view.PropertiesList:
            view.addProperty("App::PropertyString", SHOWN_BEFORE_TOGGLE, "Overlay",
                             "Shown before Show/hide frame overlays hid it: its next use "
                             "restores it")
            view.setEditorMode(SHOWN_BEFORE_TOGGLE, 2)  # bookkeeping, not a setting
        setattr(view, SHOWN_BEFORE_TOGGLE, "shown" if view.Visibility else "hidden")
    for view in views:
        view.Visibility = False
    return False
