"""Reports: plots and HTML of a calibration (matplotlib, no FreeCAD)."""
