"""The calibration engine: numpy and scipy only, never FreeCAD.

Conventions (SPEC.md section 1): lengths in mm; poses as 4x4 homogeneous
transforms ``T`` (stacked as ``(..., 4, 4)`` arrays) or as pose vectors
``x, y, z, phi, theta, psi`` with R = Rz(phi) Ry(theta) Rx(psi).
"""
