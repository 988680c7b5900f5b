# ThreePlanes Workbench: console-mode initialisation (kept thin on purpose).
# FreeCAD puts this folder on sys.path; the package does the rest when used.
