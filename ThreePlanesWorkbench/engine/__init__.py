"""The calibration engine: numpy and scipy only, never FreeCAD; it opens no file.

Its stages follow the data, lowest first; each imports only the stages below it
(``tests/engine/test_import_layers.py``)::

    measure < robot < {simulate, identify, verify} < plan < calibrate

- ``measure``    probe points -> planes -> the platform frame -> poses
- ``robot``      the parameters and what they predict: kinematics, nominal,
                 a nominal from CAD, drive and compliance models
- ``simulate``   the digital twin, a truth the estimators never see
- ``identify``   poses or probe points and displacements -> parameters
- ``verify``     poses reached against poses desired
- ``plan``       which poses to measure
- ``calibrate``  the whole calibration: pairing, checks, method, model, accuracy

Conventions (SPEC.md section 1): lengths in mm; poses as 4x4 homogeneous
transforms ``T`` (stacked as ``(..., 4, 4)`` arrays) or as pose vectors
``x, y, z, phi, theta, psi`` with R = Rz(phi) Ry(theta) Rx(psi).
"""
