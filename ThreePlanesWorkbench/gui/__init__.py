"""The GUI layer: the only one that touches FreeCADGui, Qt and Coin."""
