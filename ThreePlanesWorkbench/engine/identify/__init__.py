"""From measured poses or probe points and motor displacements to the parameters:
the paper's method (seed) and the full method, the models beyond the geometry,
what the data determine, whether the model fits, the result's type.
"""
