"""From probe points to poses: planes fitted to the points, the platform frame of
three planes, relative poses and their uncertainty, the names of the planes
checked, and the rotations and pose vectors of the SPEC's convention.
"""
