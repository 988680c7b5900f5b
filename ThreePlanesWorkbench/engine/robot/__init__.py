"""The robot's model: its geometric parameters (what a calibration identifies), the
embedded nominal, the kinematics they predict, a nominal from a CAD model, and
the drive and gravity compliance models of the motors and links.
"""
