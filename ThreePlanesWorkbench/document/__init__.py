"""The document layer: FreeCAD document objects (FreeCAD, no GUI)."""
