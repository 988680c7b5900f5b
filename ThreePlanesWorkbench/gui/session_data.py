"""What the GUI reads from the document: the calibration session and its measurements.

The document layer (``ThreePlanesWorkbench.document``) owns the objects; this
module only finds them for the commands and panels.
"""

from ThreePlanesWorkbench.gui.commands import threeplanes_objects


def sessions(doc):
    """The calibration sessions of ``doc``."""
    return threeplanes_objects(doc, "Session")


def can_calibrate(doc):
    """A session holds measured poses (the calibrate command is enabled only then)."""
    return any(threeplanes_objects(doc, "Measurement"))
