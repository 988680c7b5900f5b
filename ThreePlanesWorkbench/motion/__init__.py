"""Motion: controller drivers, a controller simulator, measurement sessions (pyserial, no FreeCAD)."""
