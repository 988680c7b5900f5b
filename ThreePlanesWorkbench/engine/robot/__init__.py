"""The robot's model: its geometric parameters (what a calibration identifies), the
embedded nominal, the kinematics they predict, a nominal from a CAD model, the
drive and gravity compliance models of the motors and links, and the pose errors
a covariance of the parameters predicts.
"""
