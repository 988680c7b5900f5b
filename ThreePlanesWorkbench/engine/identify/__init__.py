"""From measured poses or probe points and motor displacements to the parameters:
the paper's method (seed) and the full method (its fit, unknowns, point data, model,
rejection rule and motor-scale test), the models beyond the geometry and a robot's
kinematics with them, what the data determine, whether the model fits, the result's type.
"""
